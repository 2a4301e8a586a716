// The distributed sweep with real processes over real DDS transports: equality with the
// in-process sweep for 1, 2 and 4 workers, a worker SIGKILLed mid-sweep, a coordinator
// killed and restarted, a late worker, a foreign writer injecting garbage. Each test has
// its own domain id and temp folder, waits on log events (never sleeps), bounds its time
// and leaves no process or /dev/shm file behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "support/subprocess.h"
#include "util/shm.h"

using namespace std::chrono_literals;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::read_file;
using updraft::test::TempDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const std::string kBin = UPDRAFT_BIN_DIR;
const std::string kSource = UPDRAFT_SOURCE_DIR;

std::set<std::string> shm_files() {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator("/dev/shm")) {
    if (e.path().filename().string().find("fastrtps") != std::string::npos) out.insert(e.path().filename());
  }
  return out;
}

/// Largest "progress: N/" the farm has logged.
int progress_of(const std::string& log) {
  static const std::regex re("progress: (\\d+)/");
  int best = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), re); it != std::sregex_iterator(); ++it) {
    best = std::max(best, std::stoi((*it)[1]));
  }
  return best;
}

class DistributedSweep : public ::testing::Test {
 protected:
  void SetUp() override {
    shm_before_ = shm_files();
    write_experiment(100);
  }

  /// The quick preset with more runs and the paper's epochs, so that there is a
  /// "mid-sweep" to act in.
  void write_experiment(int runs) {
    runs_ = runs;
    std::string text = read_file(kSource + "/deploy/experiments/quick.textproto");
    text.replace(text.find("../aircraft/"), 12, kSource + "/deploy/aircraft/");
    text.replace(text.find("runs: 8"), 7, "runs: " + std::to_string(runs));
    text.replace(text.find("epochs: 20"), 10, "epochs: 100");
    experiment_ = tmp_.path() + "/medium.textproto";
    std::ofstream(experiment_) << text;
  }

  void TearDown() override {
    // Stop what is still running the way an operator would (SIGTERM), so that it removes
    // its shared memory; SIGKILL only what does not stop.
    for (auto& p : procs_) p->signal(SIGTERM);
    for (auto& p : procs_) p->wait(30s);
    procs_.clear();
    // A SIGKILLed process leaves its segments; the tool removes only unused ones.
    std::string out;
    run_command({"/usr/bin/env", "fastdds", "shm", "clean"}, &out, nullptr, 60s);
    updraft::remove_unused_fastdds_shm_files();
    const auto after = shm_files();
    for (const auto& f : after) EXPECT_TRUE(shm_before_.count(f)) << "left in /dev/shm: " << f;
  }

  std::map<std::string, std::string> env() const { return {{"UPDRAFT_DOMAIN_ID", std::to_string(domain_)}}; }

  Subprocess& start(const std::string& exe, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{kBin + "/" + exe, experiment_};
    argv.insert(argv.end(), extra.begin(), extra.end());
    procs_.push_back(std::make_unique<Subprocess>(argv, env()));
    return *procs_.back();
  }

  /// The in-process results of the same experiment, for comparison.
  std::string reference() {
    const std::string out = tmp_.path() + "/reference";
    std::string err;
    EXPECT_EQ(run_command({kBin + "/updraft", "sweep", "--in-process", experiment_, "--out", out, "--no-plots"}, nullptr,
                          &err),
              0)
        << err;
    return read_file(out + "/results.pb");
  }

  void wait_progress(Subprocess& farm, int at_least) {
    ASSERT_TRUE(farm.wait_for_stderr([&](const std::string& e) { return progress_of(e) >= at_least; }, 120s))
        << farm.stderr_text();
  }

  TempDir tmp_;
  std::string experiment_;
  int domain_ = 0;
  int runs_ = 100;
  std::set<std::string> shm_before_;
  std::vector<std::unique_ptr<Subprocess>> procs_;
};

class EqualityTest : public DistributedSweep, public ::testing::WithParamInterface<int> {};

TEST_P(EqualityTest, ResultsAreByteIdenticalToInProcess) {
  const int workers = GetParam();
  domain_ = 150 + workers;
  const std::string out = tmp_.path() + "/dds";
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "run", experiment_, "--workers", std::to_string(workers), "--out", out,
                         "--no-plots"},
                        nullptr, &err, 300s, env()),
            0)
      << err;
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  EXPECT_TRUE(fs::is_regular_file(out + "/report.md"));
  EXPECT_FALSE(fs::exists(out + ".state"));
  EXPECT_FALSE(fs::exists(out + ".logs"));
  // The report names the workers whose results counted: all of them, unless the sweep was
  // done before a late one joined.
  std::smatch m;
  const std::string report = read_file(out + "/report.md");
  ASSERT_TRUE(std::regex_search(report, m, std::regex("over DDS by (\\d+) worker process"))) << report;
  EXPECT_GE(std::stoi(m[1]), 1);
  EXPECT_LE(std::stoi(m[1]), workers);
}

INSTANTIATE_TEST_SUITE_P(Workers, EqualityTest, ::testing::Values(1, 2, 4));

TEST_F(DistributedSweep, WorkerKilledMidSweepIsReplacedAndNothingIsLost) {
  domain_ = 160;
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots"});
  start("updraft-atmosphere");
  start("updraft-glider");
  Subprocess& victim = start("updraft-worker", {"--name", "victim"});
  start("updraft-worker", {"--name", "survivor"});
  ASSERT_TRUE(farm.wait_for_stderr([](const std::string& e) { return e.find("worker survivor joined") != std::string::npos &&
                                                                     e.find("worker victim joined") != std::string::npos; },
                                   60s))
      << farm.stderr_text();
  wait_progress(farm, 7 * runs_ / 10);  // 10 %
  victim.signal(SIGKILL);
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text();
  std::smatch m;
  const std::string log = farm.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("worker victim lost \\(liveliness\\); re-issuing its (\\d+) unfinished runs")))
      << log;
  EXPECT_GT(std::stoi(m[1]), 0);
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

TEST_F(DistributedSweep, RestartedCoordinatorResumesFromWhatItPersisted) {
  domain_ = 161;
  const std::string out = tmp_.path() + "/dds";
  start("updraft-atmosphere");
  start("updraft-glider");
  start("updraft-worker", {"--name", "w1"});
  {
    Subprocess& first = start("updraft-farm", {"--out", out, "--no-plots"});
    wait_progress(first, 2 * 7 * runs_ / 10);  // 20 %
    first.signal(SIGKILL);
    EXPECT_EQ(first.wait(30s), 128 + SIGKILL);
  }
  EXPECT_TRUE(fs::exists(out + ".state/runs.log"));
  EXPECT_FALSE(fs::exists(out));
  Subprocess& second = start("updraft-farm", {"--out", out, "--no-plots"});
  ASSERT_EQ(second.wait(180s), 0) << second.stderr_text();
  std::smatch m;
  const std::string log = second.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("resuming from .*: (\\d+) of (\\d+) runs persisted"))) << log;
  EXPECT_GE(std::stoi(m[1]), 2 * 7 * runs_ / 10);
  EXPECT_LT(std::stoi(m[1]), 7 * runs_);
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  EXPECT_FALSE(fs::exists(out + ".state"));
}

TEST_F(DistributedSweep, LateWorkerGetsWork) {
  domain_ = 162;
  write_experiment(400);  // leaves the late worker ample work after it joins
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots"});
  start("updraft-atmosphere");
  start("updraft-glider");
  start("updraft-worker", {"--name", "early"});
  wait_progress(farm, 7 * runs_ / 10);
  Subprocess& late = start("updraft-worker", {"--name", "late"});
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text();
  EXPECT_THAT(farm.stderr_text(), HasSubstr("worker late joined"));
  late.signal(SIGTERM);
  ASSERT_EQ(late.wait(30s), 0);
  std::smatch m;
  const std::string log = late.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("worker late: (\\d+) runs done"))) << log;
  EXPECT_GT(std::stoi(m[1]), 0);
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

TEST_F(DistributedSweep, ForeignGarbageIsDroppedCountedAndLoggedOncePerWriter) {
  domain_ = 163;
  write_experiment(1000);  // long enough for the foreign writer to match while it runs
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots"});
  Subprocess& atmosphere = start("updraft-atmosphere");
  Subprocess& glider = start("updraft-glider");
  start("updraft-worker", {"--name", "w1"});
  wait_progress(farm, 7 * runs_ / 10);
  // The sweep id as the farm logs it.
  std::smatch m;
  std::string log = farm.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("sweep (s-[0-9a-f]{16})")));
  std::string fw_out, fw_err;
  ASSERT_EQ(run_command({kBin + "/foreign_writer", std::to_string(domain_), m[1], "81"}, &fw_out, &fw_err, 60s), 0)
      << fw_out << fw_err;
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text();
  log = farm.stderr_text();
  // Six bad results from one writer: one log line; the plausible duplicate ignored.
  std::regex dropped("dropped a run result from writer ([0-9a-f.|]+)");
  std::set<std::string> writers;
  int lines = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), dropped); it != std::sregex_iterator(); ++it) {
    writers.insert((*it)[1]);
    ++lines;
  }
  EXPECT_EQ(lines, 1) << log;
  EXPECT_EQ(writers.size(), 1u);
  EXPECT_TRUE(std::regex_search(log, std::regex("([1-9]\\d*) duplicate or late results ignored, 7 samples dropped"))) << log;
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  for (Subprocess* p : {&atmosphere, &glider}) p->signal(SIGTERM);
  EXPECT_EQ(atmosphere.wait(30s), 0);
  EXPECT_EQ(glider.wait(30s), 0);
  EXPECT_THAT(atmosphere.stderr_text(), HasSubstr("dropped a dataset request from writer"));
  EXPECT_THAT(atmosphere.stderr_text(), HasSubstr("dropped 1"));
  EXPECT_THAT(glider.stderr_text(), HasSubstr("dropped an air batch from writer"));
}

/// Processes whose command line mentions `needle`.
int processes_mentioning(const std::string& needle) {
  int n = 0;
  for (const auto& proc : fs::directory_iterator("/proc")) {
    const std::string pid = proc.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = read_file(proc.path() / "cmdline");
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    if (cmdline.find(needle) != std::string::npos) ++n;
  }
  return n;
}

TEST_F(DistributedSweep, CtrlCStopsEverythingAndKeepsTheFinishedRuns) {
  domain_ = 164;
  write_experiment(2000);  // long enough to be interrupted
  const std::string out = tmp_.path() + "/dds";
  // In its own process group, like a terminal's foreground job: SIGINT reaches them all.
  Subprocess cmd({kBin + "/updraft", "run", experiment_, "--workers", "2", "--out", out, "--no-plots"}, env());
  ASSERT_TRUE(cmd.wait_for_stderr([](const std::string& e) { return std::regex_search(e, std::regex("sweep quick: [1-9]\\d*/")); },
                                  120s))
      << cmd.stderr_text();
  cmd.signal(SIGINT);
  EXPECT_EQ(cmd.wait(60s), 130) << cmd.stderr_text();
  EXPECT_THAT(cmd.stderr_text(), HasSubstr("interrupted; finished runs are kept in"));
  EXPECT_EQ(processes_mentioning(out), 0);  // no orphan farm, atmosphere, glider or worker
  EXPECT_TRUE(fs::exists(out + ".state/runs.log"));
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
