// The distributed sweep with real processes over real DDS transports, and the faults a
// cluster produces: equality with the in-process sweep for 1, 2 and 4 workers; a worker
// killed, or killed and restarted at once under its name; a worker paused past its lease;
// the coordinator killed and restarted; each child killed under `updraft run` (which
// restarts it); a late worker; a foreign writer injecting garbage and a forged result.
// Each test has its own domain id and temp folder, waits on DDS events (the farm's progress
// samples, the processes' presence samples, read by a participant of the test's own; never
// log text, never sleeps), bounds its time and leaves no process or /dev/shm file behind.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <map>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "dds/data_sharing.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "pipeline/service.h"
#include "pipeline/wire.h"
#include "experiment/plan.h"
#include "support/paths.h"
#include "support/subprocess.h"
#include "support/sweep_logs.h"
#include "support/sweep_watch.h"
#include "support/sweeps.h"

using namespace std::chrono_literals;
using updraft::test::read_file;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;
using updraft::test::contributors;
using updraft::test::instance_in;
using updraft::test::children_of;
using updraft::test::cmdline_of;
using updraft::test::shm_files;
using updraft::test::swept_like_in_process;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

using updraft::test::kBin;
const std::string kSource = UPDRAFT_SOURCE_DIR;

/// A domain id of its own for each test, away from the other test binaries' (150 ... 199).
int domain_for(int n) { return 150 + n; }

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
    experiment_ = updraft::test::write_medium_experiment(tmp_.path(), runs);
  }
  int total() const { return 7 * runs_; }

  void TearDown() override {
    for (auto& p : procs_) p->signal(SIGTERM);
    for (auto& p : procs_) {
      if (p->wait(30s) < 0) p->signal(SIGKILL);
    }
    procs_.clear();
    watch_.reset();
    // Nothing may be left in /dev/shm, even after SIGKILL: the transport is UDP only
    // (deploy/dds/profiles.xml), and updraft run removes the data-sharing segments a killed
    // child leaves.
    for (const auto& f : shm_files()) EXPECT_TRUE(shm_before_.count(f)) << "left in /dev/shm: " << f;
  }

  std::map<std::string, std::string> env() const { return {{"UPDRAFT_DOMAIN_ID", std::to_string(domain_)}}; }

  Subprocess& start(const std::string& exe, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{kBin + "/" + exe, experiment_};
    argv.insert(argv.end(), extra.begin(), extra.end());
    procs_.push_back(std::make_unique<Subprocess>(argv, env()));
    return *procs_.back();
  }

  /// `updraft run` in its own process group, like a terminal's foreground job.
  Subprocess& start_run(std::vector<std::string> extra) {
    std::vector<std::string> argv{kBin + "/updraft", "run", experiment_, "--no-plots"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    procs_.push_back(std::make_unique<Subprocess>(argv, env()));
    return *procs_.back();
  }

  /// The in-process results of the same experiment, for comparison.
  std::string reference() { return updraft::test::in_process_results(experiment_, tmp_.path() + "/reference"); }

  /// The test's own reader of the sweep's progress and presence samples, on its domain.
  updraft::test::SweepWatch& watch() {
    if (!watch_) watch_ = std::make_unique<updraft::test::SweepWatch>(domain_);
    return *watch_;
  }
  /// Until the farm's progress sample counts `at_least` runs.
  void wait_progress(int at_least, std::chrono::seconds timeout = 120s) {
    ASSERT_TRUE(watch().wait_runs(static_cast<std::uint32_t>(at_least), timeout))
        << "waited for " << at_least << " runs; " << watch().describe() << "\n" << processes();
  }
  /// Until the farm's progress sample counts `n` workers alive; `runs_then`, if given, gets
  /// the runs that sample counted.
  void wait_workers_alive(std::uint32_t n, std::chrono::seconds timeout = 60s, std::uint32_t* runs_then = nullptr) {
    ASSERT_TRUE(watch().wait_progress(
        [&](const updraft::sweep::SweepProgress& p) {
          if (p.workers_alive() != n) return false;
          if (runs_then) *runs_then = p.runs_done();
          return true;
        },
        timeout))
        << "waited for " << n << " worker(s) alive; " << watch().describe() << "\n" << processes();
  }
  /// Each process the test started: running or how it ended, and the end of its log.
  std::string processes() {
    std::string text;
    for (auto& p : procs_) {
      const bool running = p->running();
      const std::string& err = p->stderr_text();
      text += "--- pid " + std::to_string(p->pid()) +
              (running ? std::string(", running") : ", exited " + std::to_string(p->exit_code().value_or(-1))) + ":\n" +
              (err.size() > 3000 ? "[...]" + err.substr(err.size() - 3000) : err) + "\n";
    }
    return text;
  }

  TempDir tmp_;
  std::string experiment_;
  int domain_ = 0;
  int runs_ = 100;
  std::set<std::string> shm_before_;
  std::vector<std::unique_ptr<Subprocess>> procs_;
  std::unique_ptr<updraft::test::SweepWatch> watch_;
};

class EqualityTest : public DistributedSweep, public ::testing::WithParamInterface<int> {};

/// Bytes sent on the loopback interface so far (/proc/net/dev): every UDP datagram between
/// the processes of one host. The process tests run one at a time (RUN_SERIAL).
std::uint64_t loopback_bytes() {
  std::ifstream in("/proc/net/dev");
  for (std::string line; std::getline(in, line);) {
    const auto colon = line.find(':');
    if (colon == std::string::npos || line.substr(0, colon).find("lo") == std::string::npos) continue;
    std::istringstream fields(line.substr(colon + 1));
    std::uint64_t value = 0;
    for (int i = 0; i < 9 && fields >> value; ++i) {
    }
    return value;  // the 9th field: bytes transmitted
  }
  ADD_FAILURE() << "no loopback interface in /proc/net/dev";
  return 0;
}

/// The flight-state bytes a sweep of `experiment` carries from gliders to workers, counted
/// from the type's size per run.
std::uint64_t flight_bytes_of(const std::string& experiment) {
  const auto plan = updraft::experiment::load_plan({experiment});
  const std::string id = updraft::pipeline::sweep_id_of(plan);
  const std::uint64_t per_run = updraft::pipeline::bulk_bounds(plan, 2, id).flight_bytes - updraft::pipeline::bulk_bounds(plan, 1, id).flight_bytes;
  return per_run * plan.total_runs();
}

TEST_P(EqualityTest, ResultsAreByteIdenticalToInProcess) {
  const int workers = GetParam();
  domain_ = domain_for(workers);
  const std::string out = tmp_.path() + "/dds";
  const std::uint64_t sent_before = loopback_bytes();
  Subprocess& run = start_run({"--workers", std::to_string(workers), "--out", out, "--no-data-sharing"});
  ASSERT_EQ(run.wait(300s), 0) << run.stderr_text();
  EXPECT_THAT(run.stderr_text(), HasSubstr("(bulk samples by UDP)"));
  // Every flight state crossed the loopback interface (what data-sharing spares, below).
  EXPECT_GE(loopback_bytes() - sent_before, flight_bytes_of(experiment_));
  // The in-process bytes, and more than one worker really shared the work.
  // Contributors (workers whose results counted) can be fewer than the workers started: the
  // farm starts once --await-workers joined or its await ran out (10 s; a loaded machine can
  // take longer to start them), and one that joins late may find every order taken.
  EXPECT_TRUE(swept_like_in_process(out, reference(), std::min(workers, 2), workers));
  EXPECT_FALSE(fs::exists(out + ".state"));
  EXPECT_FALSE(fs::exists(out + ".logs"));
}

INSTANTIATE_TEST_SUITE_P(Workers, EqualityTest, ::testing::Values(1, 2, 4));

/// Whether some child of `run` running `exe` has a data-sharing segment in /dev/shm whose
/// entity id ends in `kind` (".3": a writer's sample pool, ".4": a reader's notification).
bool child_shares(int run, const std::string& exe, const std::string& kind) {
  for (const int pid : children_of(run, exe + " ")) {
    for (const auto& name : updraft::dds::data_sharing_segments_of(pid)) {
      if (name.size() > kind.size() && name.compare(name.size() - kind.size(), kind.size(), kind) == 0) return true;
    }
  }
  return false;
}

/// Under --data-sharing: the glider's flight-state writers and the workers' readers meet in
/// shared memory, and the bytes are those of in process.
class SharedEqualityTest : public DistributedSweep, public ::testing::WithParamInterface<int> {};

TEST_P(SharedEqualityTest, ResultsThroughSharedMemoryAreByteIdenticalToInProcess) {
  const int workers = GetParam();
  domain_ = domain_for(40 + workers);
  write_experiment(300);
  const std::string out = tmp_.path() + "/dds";
  const std::uint64_t sent_before = loopback_bytes();
  Subprocess& run = start_run({"--workers", std::to_string(workers), "--out", out, "--data-sharing", "--keep-logs"});
  // The segments appear as the endpoints are made, before the first order.
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  bool glider_writes = false, worker_reads = false;
  while (!(glider_writes && worker_reads) && run.running() && std::chrono::steady_clock::now() < deadline) {
    glider_writes = glider_writes || child_shares(run.pid(), "updraft-glider", ".3");
    worker_reads = worker_reads || child_shares(run.pid(), "updraft-worker", ".4");
    std::this_thread::sleep_for(5ms);  // polling the file system: no event to wait on
  }
  EXPECT_THAT(run.stderr_text(), HasSubstr("(bulk samples by data-sharing)"));
  EXPECT_TRUE(glider_writes) << "no data-sharing writer segment of the glider seen";
  EXPECT_TRUE(worker_reads) << "no data-sharing reader segment of a worker seen";
  ASSERT_EQ(run.wait(300s), 0) << run.stderr_text();
  // The flight states went through shared memory: the loopback interface carried less than
  // a tenth of them (discovery, orders, results and presence still go by UDP).
  const std::uint64_t sent = loopback_bytes() - sent_before;
  const std::uint64_t flights = flight_bytes_of(experiment_);
  EXPECT_LT(sent, flights / 10) << sent << " bytes on the loopback interface, " << flights << " of flight states";
  // Contributors (workers whose results counted) can be fewer than the workers started: the
  // farm starts once --await-workers joined or its await ran out (10 s; a loaded machine can
  // take longer to start them), and one that joins late may find every order taken.
  EXPECT_TRUE(swept_like_in_process(out, reference(), std::min(workers, 2), workers));
  // The farm aggregated alphas while the sweep ran (the last one, at least, at the end).
  std::smatch m;
  const std::string farm_log = read_file(out + ".logs/farm.log");
  ASSERT_TRUE(std::regex_search(farm_log, m, std::regex("(\\d+) of 7 alphas aggregated while the sweep ran"))) << farm_log;
  EXPECT_GE(std::stoi(m[1]), 1);
  EXPECT_LE(std::stoi(m[1]), 6);
}

INSTANTIATE_TEST_SUITE_P(Workers, SharedEqualityTest, ::testing::Values(1, 2));

/// CPU ticks (user + system) a process has used so far, from /proc/<pid>/stat.
long cpu_ticks(int pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  if (close == std::string::npos) return -1;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  for (int i = 3; i < 14 && fields >> field; ++i) {
  }
  long user = 0, system = 0;
  fields >> user >> system;
  return user + system;
}

/// Until none of `pids` has used CPU for `quiet` (the work in flight done), or `bound` passed.
bool wait_quiet(const std::vector<int>& pids, std::chrono::milliseconds quiet, std::chrono::seconds bound) {
  const auto deadline = std::chrono::steady_clock::now() + bound;
  auto ticks = [&] {
    long sum = 0;
    for (int p : pids) sum += cpu_ticks(p);
    return sum;
  };
  long last = ticks();
  auto since = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(20ms);  // polling /proc: no event to wait on
    const long now = ticks();
    if (now != last) {
      last = now;
      since = std::chrono::steady_clock::now();
    } else if (std::chrono::steady_clock::now() - since >= quiet) {
      return true;
    }
  }
  return false;
}

/// Under --data-sharing, the glider (whose pool the workers map) or a worker (which maps it)
/// killed mid-sweep: restarted, the sweep ends byte-identical, and what the dead one left in
/// /dev/shm is gone (TearDown checks). The victim is killed while nothing is in flight (the
/// farm stopped, every other child idle): Fast DDS 2.9.1 leaves an interprocess mutex locked
/// when a process dies while it notifies a peer through shared memory, and the peer then
/// aborts ("owner died without unlocking"), so killing one mid-delivery takes a peer down too
/// (README says so; the supervisor restarts it and the bytes stay right). This test is about
/// what updraft run cleans up, not that race.
class SharedSupervisedTest : public DistributedSweep, public ::testing::WithParamInterface<std::string> {};

TEST_P(SharedSupervisedTest, AKilledChildsSegmentsAreRemovedAndTheSweepFinishesByteIdentical) {
  const std::string victim = GetParam();
  domain_ = domain_for(victim == "glider" ? 45 : 46);
  write_experiment(1500);
  const std::string out = tmp_.path() + "/dds";
  Subprocess& run = start_run({"--workers", "2", "--out", out, "--data-sharing"});
  wait_progress(1);
  const auto pids = children_of(run.pid(), "updraft-" + victim + " ");
  ASSERT_FALSE(pids.empty()) << "no child runs updraft-" << victim;
  ASSERT_FALSE(updraft::dds::data_sharing_segments_of(pids.front()).empty()) << "the " << victim << " shares nothing";
  const auto farm = children_of(run.pid(), "updraft-farm ");
  ASSERT_EQ(farm.size(), 1u);
  std::vector<int> others;
  for (const char* exe : {"updraft-atmosphere ", "updraft-glider ", "updraft-worker "}) {
    for (int p : children_of(run.pid(), exe)) others.push_back(p);
  }
  wait_progress(total() / 10);  // (the processes found first: the farm is stopped at once)
  kill(farm.front(), SIGSTOP);  // no new order; what is in flight ends
  const bool quiet = wait_quiet(others, 300ms, 10s);
  kill(pids.front(), SIGKILL);
  kill(farm.front(), SIGCONT);
  ASSERT_TRUE(quiet) << "the pipeline never went idle with the farm stopped";
  ASSERT_EQ(run.wait(300s), 0) << run.stderr_text();
  EXPECT_THAT(run.stderr_text(), HasSubstr("done after 1 restart(s)"));
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  EXPECT_TRUE(updraft::dds::data_sharing_segments_of(pids.front()).empty());
}

INSTANTIATE_TEST_SUITE_P(Children, SharedSupervisedTest, ::testing::Values("glider", "worker"));

TEST_F(DistributedSweep, WorkerKilledMidSweepIsReplacedAndNothingIsLost) {
  domain_ = domain_for(10);
  write_experiment(1500);
  const std::string out = tmp_.path() + "/dds";
  // No work before both workers are alive: a second worker seen late could find the sweep over.
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots", "--await-workers", "2", "--await-s", "120"});
  start("updraft-atmosphere");
  start("updraft-glider");
  Subprocess& victim = start("updraft-worker", {"--name", "victim"});
  start("updraft-worker", {"--name", "survivor"});
  wait_workers_alive(2);
  wait_progress(total() / 10);
  victim.signal(SIGKILL);
  // (within the farm's 120 s of awaiting two workers: one left must not hold the sweep until then)
  ASSERT_EQ(farm.wait(90s), 0) << farm.stderr_text();
  std::smatch m;
  const std::string log = farm.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("worker victim \\(instance [0-9a-f]{24}\\) lost \\(liveliness\\); "
                                                   "re-issuing its (\\d+) order\\(s\\), (\\d+) unfinished runs")))
      << log;
  EXPECT_GT(std::stoi(m[2]), 0);
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

TEST_F(DistributedSweep, AWorkerRestartedAtOnceUnderItsNameIsANewMemberAndTheSweepFinishes) {
  domain_ = domain_for(11);
  write_experiment(1500);
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots"});
  start("updraft-atmosphere");
  start("updraft-glider");
  Subprocess& first = start("updraft-worker", {"--name", "w1"});
  const auto present = watch().wait_present("w1", updraft::sweep::ROLE_WORKER);
  ASSERT_TRUE(present) << "no presence sample of w1";
  const std::string old_instance = *present;
  wait_progress(total() / 10);
  // What a supervisor, a Slurm requeue or a pod restart does: kill, start again at once.
  first.signal(SIGKILL);
  first.wait(10s);
  Subprocess& second = start("updraft-worker", {"--name", "w1"});
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text();
  const std::string new_instance = instance_in(second.stderr_text());
  ASSERT_FALSE(new_instance.empty());
  EXPECT_NE(new_instance, old_instance);
  const std::string log = farm.stderr_text();
  EXPECT_THAT(log, HasSubstr("worker w1 (instance " + old_instance + ") lost (liveliness)"));
  EXPECT_THAT(log, HasSubstr("worker w1 (instance " + new_instance + ") joined"));
  EXPECT_THAT(log, ::testing::Not(HasSubstr("worker w1 (instance " + new_instance + ") lost")));
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  EXPECT_EQ(contributors(out), 2) << "the old instance and the new one";
}

TEST_F(DistributedSweep, APausedWorkerLosesItsRunsComesBackAndNothingCountsTwice) {
  domain_ = domain_for(12);
  write_experiment(2500);
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots"});
  start("updraft-atmosphere");
  start("updraft-glider");
  // The paused worker is the only one while it is stopped and until it is back: with a second
  // worker at work meanwhile, the sweep could end before the farm saw it alive again (CI, under
  // load, once finished the last 8 000 runs in the 1.3 s the resumed worker took).
  Subprocess& paused = start("updraft-worker", {"--name", "paused"});
  wait_workers_alive(1);
  wait_progress(total() / 10);
  paused.signal(SIGSTOP);  // longer than its 1.5 s lease: the farm counts no worker alive
  wait_workers_alive(0, 30s);
  paused.signal(SIGCONT);  // and then one again, which the rest of the sweep needs
  wait_workers_alive(1, 30s);
  start("updraft-worker", {"--name", "other"});  // which shares what is left
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text();
  const std::string log = farm.stderr_text();
  EXPECT_THAT(log, ::testing::ContainsRegex("worker paused .* lost"));
  EXPECT_THAT(log, ::testing::ContainsRegex("worker paused .* alive again"));
  EXPECT_TRUE(updraft::test::all_runs_in_intact(log, total())) << log;
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

TEST_F(DistributedSweep, AGliderFrozenPastItsParticipantsLeaseStartsAgainWithANewOneAndTheSweepFinishes) {
  // GIVEN a sweep under way (plain discovery: no server whose loss would renew anything),
  // with work handed out once both workers are alive
  domain_ = domain_for(17);
  write_experiment(2500);
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots", "--await-workers", "2", "--await-s", "120"});
  start("updraft-atmosphere");
  Subprocess& glider = start("updraft-glider");
  start("updraft-worker", {"--name", "w1"});
  start("updraft-worker", {"--name", "w2"});
  wait_workers_alive(2);
  wait_progress(total() / 10);
  const std::string old_instance = instance_in(glider.stderr_text());
  // WHEN the glider is frozen past its participant's 10-s lease (the fault itself: every peer
  // drops it; the chaos soak saw one such glider "alive again" to the farm that then never
  // returned an order, stalling the sweep for 24 minutes)
  glider.signal(SIGSTOP);
  std::this_thread::sleep_for(12s);
  glider.signal(SIGCONT);
  // THEN it sees that it was frozen and starts again with a new participant, which the farm
  // takes on, and the sweep ends with the in-process bytes
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text() << "\nthe glider's log:\n" << glider.stderr_text();
  ASSERT_THAT(glider.stderr_text(), ::testing::ContainsRegex("this process was frozen for 1[0-9]\\.[0-9] s"));
  const std::string new_instance = instance_in(glider.stderr_text().substr(glider.stderr_text().find("was frozen for")));
  ASSERT_FALSE(new_instance.empty()) << glider.stderr_text();
  EXPECT_NE(new_instance, old_instance);
  const std::string log = farm.stderr_text();
  EXPECT_THAT(log, ::testing::ContainsRegex("glider [^ ]+ \\(instance " + new_instance + "\\) joined"));
  EXPECT_TRUE(updraft::test::all_runs_in_intact(log, total())) << log;
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  // ... while the processes nobody froze kept their participants
  EXPECT_THAT(log, ::testing::Not(::testing::HasSubstr("was frozen for"))) << log;
}

TEST_F(DistributedSweep, RestartedCoordinatorResumesFromWhatItPersisted) {
  domain_ = domain_for(13);
  write_experiment(500);
  const std::string out = tmp_.path() + "/dds";
  start("updraft-atmosphere");
  start("updraft-glider");
  Subprocess& w1 = start("updraft-worker", {"--name", "w1"});
  {
    Subprocess& first = start("updraft-farm", {"--out", out, "--no-plots"});
    wait_progress(2 * total() / 10);
    // The only worker stopped first: the 3 500 runs take under a second, and the kill must
    // land before the last.
    w1.signal(SIGSTOP);
    first.signal(SIGKILL);
    EXPECT_EQ(first.wait(30s), 128 + SIGKILL);
    w1.signal(SIGCONT);
  }
  EXPECT_TRUE(fs::exists(out + ".state/runs.log"));
  EXPECT_FALSE(fs::exists(out));
  Subprocess& second = start("updraft-farm", {"--out", out, "--no-plots"});
  ASSERT_EQ(second.wait(180s), 0) << processes();
  std::smatch m;
  const std::string log = second.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("resuming from .*: (\\d+) of (\\d+) runs persisted"))) << log;
  EXPECT_GE(std::stoi(m[1]), 2 * total() / 10);
  EXPECT_LT(std::stoi(m[1]), total());
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  EXPECT_FALSE(fs::exists(out + ".state"));
}

TEST_F(DistributedSweep, LateWorkerGetsWork) {
  domain_ = domain_for(14);
  write_experiment(2000);  // leaves the late worker ample work after it joins
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots"});
  start("updraft-atmosphere");
  start("updraft-glider");
  Subprocess& early = start("updraft-worker", {"--name", "early"});
  wait_progress(total() / 10);
  // The early worker stopped until the late one has returned a result: else the early one
  // could end the sweep before the late one is seen (a fresh process takes a second or two).
  early.signal(SIGSTOP);
  std::uint32_t runs_held = 0;
  wait_workers_alive(0, 30s, &runs_held);
  Subprocess& late = start("updraft-worker", {"--name", "late"});
  wait_progress(static_cast<int>(runs_held) + 1);
  early.signal(SIGCONT);
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text();
  EXPECT_THAT(farm.stderr_text(), HasSubstr("worker late (instance"));
  late.signal(SIGTERM);
  ASSERT_EQ(late.wait(30s), 0);
  std::smatch m;
  const std::string log = late.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("worker late: (\\d+) runs done"))) << log;
  EXPECT_GT(std::stoi(m[1]), 0);
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

TEST_F(DistributedSweep, ForeignGarbageAndAForgedResultAreDroppedCountedAndLoggedOncePerWriter) {
  domain_ = domain_for(15);
  write_experiment(3000);  // long enough for the foreign writer to match while it runs
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots"});
  Subprocess& atmosphere = start("updraft-atmosphere");
  Subprocess& glider = start("updraft-glider");
  Subprocess& w1 = start("updraft-worker", {"--name", "w1"});
  wait_progress(total() / 10);
  // The only worker stopped while the foreign writer matches and writes: the sweep cannot end
  // before its samples arrive (its late results count as the duplicates they are, never drops).
  w1.signal(SIGSTOP);
  wait_workers_alive(0, 30s);
  std::smatch m;
  std::string log = farm.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("sweep (s-[0-9a-f]{16})")));
  const std::string sweep_id = m[1];
  // The last run of the last alpha: surely not done yet, and held by nobody.
  std::string fw_out, fw_err;
  ASSERT_EQ(run_command({kBin + "/foreign_writer", "garbage", std::to_string(domain_), sweep_id, "81", instance_in(log),
                         instance_in(atmosphere.stderr_text()), instance_in(glider.stderr_text()), "6",
                         std::to_string(runs_ - 1)},
                        &fw_out, &fw_err, 60s),
            0)
      << fw_out << fw_err;
  w1.signal(SIGCONT);
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text();
  log = farm.stderr_text();
  // Eight bad results and a forged one, from one writer: one log line, nine drops.
  std::regex dropped("dropped (run results|a run result) from writer ([0-9a-f.|]+)");
  std::set<std::string> writers;
  int lines = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), dropped); it != std::sregex_iterator(); ++it) {
    writers.insert((*it)[2]);
    ++lines;
  }
  EXPECT_EQ(lines, 1) << log;
  EXPECT_EQ(writers.size(), 1u);
  EXPECT_THAT(log, HasSubstr("0 integrity errors, 9 samples dropped"));
  // The forgery did not count: the run's numbers are the real worker's.
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  for (Subprocess* p : {&atmosphere, &glider}) p->signal(SIGTERM);
  EXPECT_EQ(atmosphere.wait(30s), 0);
  EXPECT_EQ(glider.wait(30s), 0);
  EXPECT_THAT(atmosphere.stderr_text(), HasSubstr("dropped a work order from writer"));
  EXPECT_THAT(atmosphere.stderr_text(), HasSubstr("dropped 1"));
  EXPECT_THAT(glider.stderr_text(), HasSubstr("dropped an air batch from writer"));
}

TEST_F(DistributedSweep, AResultFromAWriterThatHoldsNothingIsDroppedAndNamed) {
  domain_ = domain_for(16);
  write_experiment(3000);
  const std::string out = tmp_.path() + "/dds";
  Subprocess& farm = start("updraft-farm", {"--out", out, "--no-plots"});
  Subprocess& atmosphere = start("updraft-atmosphere");
  Subprocess& glider = start("updraft-glider");
  Subprocess& w1 = start("updraft-worker", {"--name", "w1"});
  wait_progress(total() / 10);
  w1.signal(SIGSTOP);  // as above: the sweep held while the forger writes
  wait_workers_alive(0, 30s);
  std::smatch m;
  const std::string before = farm.stderr_text();
  ASSERT_TRUE(std::regex_search(before, m, std::regex("sweep (s-[0-9a-f]{16})")));
  const std::string sweep_id = m[1];
  // A result in every field plausible, for the last run of the last alpha (surely not done
  // yet), from an instance that holds nothing: its own, so it passes the wire checks.
  std::string fw_out, fw_err;
  ASSERT_EQ(run_command({kBin + "/foreign_writer", "forge", std::to_string(domain_), sweep_id, "81", instance_in(before),
                         instance_in(atmosphere.stderr_text()), instance_in(glider.stderr_text()), "6",
                         std::to_string(runs_ - 1)},
                        &fw_out, &fw_err, 60s),
            0)
      << fw_out << fw_err;
  w1.signal(SIGCONT);
  ASSERT_EQ(farm.wait(180s), 0) << farm.stderr_text();
  const std::string log = farm.stderr_text();
  EXPECT_THAT(log, ::testing::ContainsRegex("dropped a run result from writer [0-9a-f.|]+: run \\(alpha 6, run " +
                                            std::to_string(runs_ - 1) + "\\) is not held by instance [0-9a-f]{24} under order 1"));
  EXPECT_THAT(log, HasSubstr("0 integrity errors, 1 samples dropped"));
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

/// One child of `updraft run` killed mid-sweep: restarted, the sweep finishes byte-identical.
class SupervisedTest : public DistributedSweep, public ::testing::WithParamInterface<std::string> {};

TEST_P(SupervisedTest, AKilledChildIsRestartedAndTheSweepFinishesByteIdentical) {
  const std::string victim = GetParam();
  domain_ = domain_for(20 + static_cast<int>(std::hash<std::string>{}(victim) % 10));
  write_experiment(1500);
  const std::string out = tmp_.path() + "/dds";
  Subprocess& run = start_run({"--workers", "2", "--out", out});
  wait_progress(1);
  const auto pids = children_of(run.pid(), "updraft-" + victim + " ");
  ASSERT_FALSE(pids.empty()) << "no child runs updraft-" << victim;
  wait_progress(total() / 10);
  kill(pids.front(), SIGKILL);
  ASSERT_EQ(run.wait(300s), 0) << run.stderr_text();
  const std::string err = run.stderr_text();
  EXPECT_THAT(err, ::testing::ContainsRegex("exited with signal 9 \\(Killed\\); restarting in 0.5 s"));
  EXPECT_THAT(err, HasSubstr("done after 1 restart(s)"));
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  if (victim == "farm") {
    // The new farm resumed from the run log rather than starting over.
    std::smatch m;
    const std::string farm_log = read_file(out + ".logs/farm.log");
    ASSERT_TRUE(std::regex_search(farm_log, m, std::regex("resuming from .*: (\\d+) of (\\d+) runs persisted"))) << farm_log;
    EXPECT_GT(std::stoi(m[1]), 0);
  }
}

INSTANTIATE_TEST_SUITE_P(Children, SupervisedTest, ::testing::Values("worker", "glider", "atmosphere", "farm"));

TEST_F(DistributedSweep, RestartsAreBoundedAndTheFailureNamesTheChild) {
  domain_ = domain_for(30);
  const std::string out = tmp_.path() + "/dds";
  // Profiles without the flight states' one: every service starts but the worker, which
  // exits at once, again and again; updraft run gives up after the bound and shows its
  // last lines.
  std::string xml = read_file(kSource + "/deploy/dds/profiles.xml");
  const auto cut_from = xml.find("<data_reader profile_name=\"updraft.routed_bulk\">");
  ASSERT_NE(cut_from, std::string::npos);
  xml.erase(cut_from, xml.find("</data_reader>", cut_from) + 14 - cut_from);
  const std::string qos = tmp_.path() + "/no-bulk.xml";
  std::ofstream(qos) << xml;
  Subprocess& run = start_run({"--workers", "1", "--out", out, "--qos", qos, "--max-restarts", "2"});
  EXPECT_EQ(run.wait(120s), 1) << run.stderr_text();
  const std::string err = run.stderr_text();
  EXPECT_THAT(err, ::testing::ContainsRegex("exited with code 1 and is not restarted: 2 restarts in the last minute"));
  EXPECT_THAT(err, HasSubstr("Its last lines:"));
  EXPECT_THAT(err, HasSubstr("cannot create"));
  EXPECT_TRUE(children_of(run.pid()).empty());
}

TEST_F(DistributedSweep, CtrlCStopsEveryChildAndKeepsTheFinishedRuns) {
  domain_ = domain_for(31);
  write_experiment(5000);  // long enough to be interrupted
  const std::string out = tmp_.path() + "/dds";
  Subprocess& cmd = start_run({"--workers", "2", "--out", out});
  wait_progress(1);
  // farm, atmosphere, glider, 2 workers
  const auto pids = children_of(cmd.pid());
  ASSERT_EQ(pids.size(), 5u);
  std::map<int, std::string> cmdlines;
  for (int pid : pids) cmdlines[pid] = cmdline_of(pid);
  cmd.signal(SIGINT);
  EXPECT_EQ(cmd.wait(60s), 130) << cmd.stderr_text();
  EXPECT_THAT(cmd.stderr_text(), HasSubstr("interrupted; finished runs are kept in"));
  for (const auto& [pid, line] : cmdlines) {
    EXPECT_NE(cmdline_of(pid), line) << "still running: " << pid << " " << line;
  }
  EXPECT_TRUE(fs::exists(out + ".state/runs.log"));
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(DistributedSweep, AStudyIsOneSweepThroughTheFarmAndResumesVariantByVariant) {
  domain_ = domain_for(32);
  // GIVEN a study of the medium experiment (7 x 300 runs) and two variants, one of them with
  // another data shape (window 4): 6300 runs
  write_experiment(300);
  const std::string study = tmp_.path() + "/resume.textproto";
  std::ofstream(study) << "name: \"resume\"\nbase: \"" << experiment_ << "\"\n"
                       << "axis { name: \"training w\" variant { name: \"skewed\" overrides: \"training { w_min_m_s: -3 "
                          "w_max_m_s: 1 }\" } }\n"
                       << "axis { name: \"inputs\" variant { name: \"vy-only\" overrides: \"features { feature: "
                          "[VERTICAL_SPEED] window: 4 }\" } }\n";
  const std::string out = tmp_.path() + "/study";
  const std::vector<std::string> argv{kBin + "/updraft", "study", study, "--out", out, "--no-plots", "--workers", "2",
                                      "--domain", std::to_string(domain_)};
  {
    // WHEN it runs through the farm and is interrupted past a third of its runs
    procs_.push_back(std::make_unique<Subprocess>(argv, env()));
    Subprocess& first = *procs_.back();
    wait_progress(1, 180s);
    const auto workers = children_of(first.pid(), "updraft-worker ");
    ASSERT_EQ(workers.size(), 2u);
    wait_progress(2500, 180s);
    // (its workers stopped first: the 6 300 runs take about a second, and the interrupt must
    // come before the last; they go on once it is sent, to take their own)
    for (int pid : workers) ::kill(pid, SIGSTOP);
    // THEN it was one sweep of all three variants, not one per variant
    EXPECT_THAT(first.stderr_text(), HasSubstr("3 variant(s), 6300 runs, as one sweep through the farm with 2 workers"));
    EXPECT_THAT(first.stderr_text(), HasSubstr("and 2 more experiment(s), 6300 runs"));
    first.signal(SIGINT);
    for (int pid : workers) ::kill(pid, SIGCONT);
    EXPECT_EQ(first.wait(60s), 130) << first.stderr_text();
  }
  // ... nothing is written before the end; each variant keeps its runs in a log of its own:
  // the base's complete, the next one's begun
  EXPECT_TRUE(fs::exists(out + "/base.state/runs.log"));
  EXPECT_TRUE(fs::exists(out + "/skewed.state/runs.log"));
  EXPECT_FALSE(fs::exists(out + "/base/results.pb"));
  // WHEN it runs again, to the end
  procs_.push_back(std::make_unique<Subprocess>(argv, env()));
  Subprocess& second = *procs_.back();
  ASSERT_EQ(second.wait(300s), 0) << second.stderr_text();
  // THEN every variant's results are the bytes of the study swept in process, and a variant
  // that was under way says how many of its runs came from the earlier farm's log
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "study", study, "--out", tmp_.path() + "/in-process", "--no-plots"}, nullptr,
                        &err),
            0)
      << err;
  std::map<std::string, int> resumed;
  for (const char* v : {"base", "skewed", "vy-only"}) {
    EXPECT_EQ(read_file(out + "/" + v + "/results.pb"), read_file(tmp_.path() + "/in-process/" + v + "/results.pb")) << v;
    const std::string report = read_file(out + "/" + v + "/report.md");
    EXPECT_THAT(report, HasSubstr("one of 3 experiments swept together")) << v;
    std::smatch m;
    resumed[v] = std::regex_search(report, m, std::regex("\\((\\d+) of the 2100 runs resumed from the run log")) ? std::stoi(m[1]) : 0;
    EXPECT_FALSE(fs::exists(out + "/" + v + ".state")) << v;
  }
  // What was in the logs when interrupted (past 2500 runs, fewer than all) was not computed
  // again: the base (the first 2100) was in its log by then, but for what was in flight.
  const int total = resumed["base"] + resumed["skewed"] + resumed["vy-only"];
  EXPECT_GE(resumed["base"], 2100 - 256) << "the base was (nearly) all in its log: not computed again";
  EXPECT_GE(total, 2500 - 256) << "at most the runs in flight (2 workers x 2 orders x 64) were lost to the interrupt";
  EXPECT_LT(total, 6300);
  EXPECT_THAT(read_file(out + "/study.md"), HasSubstr("as one sweep, 2 workers"));
}

TEST_F(DistributedSweep, AChildTheFarmCannotSeeWhileItRunsIsRestarted) {
  domain_ = domain_for(33);
  write_experiment(2000);  // long enough to still be under way 20 s after the glider stops answering
  const std::string out = tmp_.path() + "/dds";
  Subprocess& cmd = start_run({"--workers", "1", "--out", out});
  wait_progress(1);
  // WHEN the glider stops taking part while its process still runs (stopped: no liveliness,
  // as a participant whose DDS match never completed looks to the farm)
  const auto gliders = children_of(cmd.pid(), "updraft-glider");
  ASSERT_EQ(gliders.size(), 1u);
  ::kill(gliders[0], SIGSTOP);
  // THEN after 20 s of waiting for it, updraft run stops it to restart it
  ASSERT_TRUE(cmd.wait_for_stderr(
      [](const std::string& e) { return e.find("the farm has not seen the glider for 20 s, though glider-1 runs") != std::string::npos; },
      90s))
      << cmd.stderr_text();
  // AND it stays wedged (stopped, it cannot take the SIGTERM): it is killed 5 s later and
  // restarted, and the sweep ends whole
  ASSERT_EQ(cmd.wait(300s), 0) << cmd.stderr_text();
  EXPECT_THAT(cmd.stderr_text(), HasSubstr("glider-1 did not stop after SIGTERM; killing it"));
  EXPECT_THAT(cmd.stderr_text(), HasSubstr("glider-1 exited with signal 9 (Killed); restarting"));
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

}  // namespace

namespace {

TEST_F(DistributedSweep, TheFarmSyncsItsRunLogToTheDiskAsResultsComeIn) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "LeakSanitizer does not run under ptrace (strace)";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  GTEST_SKIP() << "LeakSanitizer does not run under ptrace (strace)";
#endif
#endif
  // GIVEN a sweep whose writes and data syncs are traced (strace follows updraft run's
  // children, the farm among them, and names each descriptor's file)
  const std::string strace = "/usr/bin/strace";
  if (!fs::exists(strace) || run_command({strace, "-f", "-qq", "--seccomp-bpf", "-e", "trace=write", "/bin/true"}, nullptr, nullptr) != 0)
    GTEST_SKIP() << "no strace, or no ptrace here";
  domain_ = domain_for(34);
  write_experiment(300);  // 2 100 runs: many results, flushed as they come
  const std::string out = tmp_.path() + "/dds";
  const std::string trace = tmp_.path() + "/trace";
  std::vector<std::string> argv{strace, "-f", "-y", "-qq", "--seccomp-bpf", "-e", "trace=write,fdatasync,fsync", "-o",
                                trace, kBin + "/updraft", "run", experiment_, "--no-plots", "--workers", "1", "--out", out};
  procs_.push_back(std::make_unique<Subprocess>(argv, env()));
  ASSERT_EQ(procs_.back()->wait(300s), 0) << procs_.back()->stderr_text();
  // THEN the run log was synced to the disk again and again, the last time after its last
  // write (an fflush alone leaves the records in the page cache, lost with the power), and
  // the results are whole
  const std::string log = "<" + fs::weakly_canonical(out).string() + ".state/runs.log>";
  std::istringstream calls(read_file(trace));
  std::size_t writes = 0, syncs = 0;
  bool synced_since_write = false;
  for (std::string line; std::getline(calls, line);) {
    const auto at = line.find(log);
    if (at == std::string::npos) continue;
    if (line.find("write(") != std::string::npos && line.find("write(") < at) {
      ++writes;
      synced_since_write = false;
    } else if (line.find("sync(") != std::string::npos) {
      ++syncs;
      synced_since_write = true;
    }
  }
  EXPECT_GE(writes, 2u) << "the header and records";
  EXPECT_GE(syncs, 2u) << "the header's sync and the records'";
  EXPECT_TRUE(synced_since_write) << "written after its last sync: " << writes << " writes, " << syncs << " syncs";
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

}  // namespace
