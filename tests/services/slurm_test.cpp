// The sweep under Slurm, a real distributed engine: a single-node cluster brought up here on
// localhost (munged with its own key and socket, slurmctld, slurmd; no systemd), the batch
// script of deploy/slurm submitted with sbatch. Its results must be byte-identical to in
// process; a job cancelled mid-run resumes from the run log when submitted again.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include "support/subprocess.h"
#include "support/sweep_logs.h"
#include "support/sweeps.h"
#include "util/rng.h"

using namespace std::chrono_literals;
using updraft::test::progress_of;
using updraft::test::read_file;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const std::string kBin = UPDRAFT_BIN_DIR;
const std::string kSource = UPDRAFT_SOURCE_DIR;

bool installed(const char* path) { return access(path, X_OK) == 0; }

/// Polls `done` every 200 ms until it holds or `timeout` passes (for daemons and jobs that
/// offer no event to wait on but their command-line tools).
template <class Done>
bool eventually(Done&& done, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(200ms);
  }
  return true;
}

class SlurmCluster : public ::testing::Test {
 protected:
  void SetUp() override {
    if (geteuid() != 0) GTEST_SKIP() << "needs root (slurmd runs jobs as root here)";
    for (const char* p : {"/usr/sbin/munged", "/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/bin/sbatch"}) {
      ASSERT_TRUE(installed(p)) << p << " missing: scripts/setup installs slurm-wlm and munge";
    }
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    host_ = host;
    const std::string dir = tmp_.path();
    // munge with a key of our own and its own socket (the folder must be private).
    fs::create_directories(dir + "/munge");
    fs::permissions(dir + "/munge", fs::perms::owner_all);
    {
      updraft::Rng rng(static_cast<std::uint64_t>(getpid()) * 7919U + 17U);
      std::ofstream key(dir + "/munge/key", std::ios::binary);
      for (int i = 0; i < 128; ++i) {
        const auto v = rng.next_u64();
        key.write(reinterpret_cast<const char*>(&v), sizeof v);
      }
    }
    fs::permissions(dir + "/munge/key", fs::perms::owner_read | fs::perms::owner_write);
    daemons_.push_back(std::make_unique<Subprocess>(std::vector<std::string>{
        "/usr/sbin/munged", "-F", "-f", "--socket=" + dir + "/munge/sock", "--key-file=" + dir + "/munge/key",
        "--log-file=" + dir + "/munge/log", "--pid-file=" + dir + "/munge/pid", "--seed-file=" + dir + "/munge/seed"}));
    ASSERT_TRUE(eventually([&] { return fs::exists(dir + "/munge/sock"); }, 20s)) << daemons_.back()->stderr_text();
    // Slurm on ports of this test alone.
    const int port = 17000 + (getpid() % 500) * 2;
    for (const char* d : {"state", "spool", "jobs"}) fs::create_directories(dir + "/" + d);
    conf_ = dir + "/slurm.conf";
    std::ofstream(conf_) << "ClusterName=updrafttest\nSlurmctldHost=" << host_ << "\nSlurmUser=root\nSlurmdUser=root\n"
                         << "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" << dir << "/munge/sock\n"
                         << "SlurmctldPort=" << port << "\nSlurmdPort=" << port + 1 << "\nStateSaveLocation=" << dir
                         << "/state\nSlurmdSpoolDir=" << dir << "/spool\nSlurmctldPidFile=" << dir
                         << "/slurmctld.pid\nSlurmdPidFile=" << dir << "/slurmd.pid\n"
                         << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSchedulerType=sched/builtin\n"
                         << "SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\nReturnToService=2\nMpiDefault=none\n"
                         << "JobCompType=jobcomp/none\nAccountingStorageType=accounting_storage/none\nKillWait=5\n"
                         << "NodeName=" << host_ << " CPUs=2 State=UNKNOWN\nPartitionName=debug Nodes=" << host_
                         << " Default=YES MaxTime=INFINITE State=UP\n";
    env_ = {{"SLURM_CONF", conf_}};
    daemons_.push_back(std::make_unique<Subprocess>(std::vector<std::string>{"/usr/sbin/slurmctld", "-D", "-f", conf_}, env_));
    daemons_.push_back(
        std::make_unique<Subprocess>(std::vector<std::string>{"/usr/sbin/slurmd", "-D", "-f", conf_, "-N", host_}, env_));
    ASSERT_TRUE(eventually(
        [&] {
          std::string out;
          return run_command({"/usr/bin/sinfo", "-h", "-o", "%t"}, &out, nullptr, 10s, env_) == 0 &&
                 out.find("idle") != std::string::npos;
        },
        60s))
        << daemons_[1]->stderr_text() << daemons_[2]->stderr_text();
    experiment_ = updraft::test::write_medium_experiment(dir, 3000);
  }

  void TearDown() override {
    if (!conf_.empty()) {
      run_command({"/usr/bin/scancel", "--full", "--user=root"}, nullptr, nullptr, 10s, env_);
      EXPECT_TRUE(eventually([&] { return queue().empty(); }, 60s)) << "jobs left: " << queue();
    }
    daemons_.clear();  // SIGKILL to each daemon's group
    // Nothing of the jobs may outlive the test.
    for (const auto& proc : fs::directory_iterator("/proc")) {
      const std::string pid = proc.path().filename().string();
      if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
      std::string cmdline = read_file(proc.path() / "cmdline");
      std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
      if (cmdline.find(tmp_.path()) != std::string::npos && cmdline.find("updraft") != std::string::npos) {
        ADD_FAILURE() << "left running: " << cmdline;
        kill(std::stoi(pid), SIGKILL);
      }
    }
  }

  std::string queue() {
    std::string out;
    run_command({"/usr/bin/squeue", "-h", "-o", "%i %T"}, &out, nullptr, 10s, env_);
    return out;
  }

  /// sbatch from the repository root, as the script asks; returns sbatch's exit code.
  int submit(const std::string& out_dir, bool wait, std::string* job_id) {
    std::vector<std::string> argv{"/bin/sh", "-c",
                                  "cd " + kSource + " && exec /usr/bin/sbatch --parsable " +
                                      std::string(wait ? "--wait " : "") + "--output=" + tmp_.path() +
                                      "/jobs/%j.log --export=ALL,UPDRAFT_BIN=" + kBin +
                                      " deploy/slurm/updraft-sweep.sbatch " + experiment_ + " " + out_dir};
    std::string out, err;
    const int rc = run_command(argv, &out, &err, 600s, env_);
    if (job_id) *job_id = out.substr(0, out.find_first_of(";\n"));
    if (rc != 0) ADD_FAILURE() << "sbatch: " << out << err;
    return rc;
  }

  std::string job_log(const std::string& id) { return read_file(tmp_.path() + "/jobs/" + id + ".log"); }

  std::string reference() { return updraft::test::in_process_results(experiment_, tmp_.path() + "/reference"); }

  TempDir tmp_;
  std::string host_;
  std::string conf_;
  std::string experiment_;
  std::map<std::string, std::string> env_;
  std::vector<std::unique_ptr<Subprocess>> daemons_;
};

TEST_F(SlurmCluster, ABatchJobSweepsByteIdenticalToInProcess) {
  const std::string out = tmp_.path() + "/sweep";
  std::string id;
  ASSERT_EQ(submit(out, true, &id), 0);
  const std::string log = job_log(id);
  EXPECT_THAT(log, HasSubstr("all 21000 runs in"));
  EXPECT_THAT(log, ::testing::ContainsRegex("worker w" + id + "-0 \\(instance [0-9a-f]+\\) joined"));
  EXPECT_THAT(log, ::testing::ContainsRegex("worker w" + id + "-1 \\(instance [0-9a-f]+\\) joined"));
  EXPECT_TRUE(updraft::test::swept_like_in_process(out, reference(), 2, 2));
}

TEST_F(SlurmCluster, ACancelledJobResumesFromItsRunLogWhenSubmittedAgain) {
  const std::string out = tmp_.path() + "/sweep";
  std::string first;
  ASSERT_EQ(submit(out, false, &first), 0);
  ASSERT_TRUE(eventually([&] { return progress_of(job_log(first)) >= 21000 / 5; }, 120s)) << job_log(first);
  ASSERT_EQ(run_command({"/usr/bin/scancel", first}, nullptr, nullptr, 10s, env_), 0);
  ASSERT_TRUE(eventually([&] { return queue().empty(); }, 60s)) << queue();
  EXPECT_TRUE(fs::exists(out + ".state/runs.log"));
  EXPECT_FALSE(fs::exists(out));
  std::string second;
  ASSERT_EQ(submit(out, true, &second), 0);
  std::smatch m;
  const std::string log = job_log(second);
  ASSERT_TRUE(std::regex_search(log, m, std::regex("resuming from .*: (\\d+) of 21000 runs persisted"))) << log;
  EXPECT_GE(std::stoi(m[1]), 21000 / 5);
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
  EXPECT_FALSE(fs::exists(out + ".state"));
}

}  // namespace
