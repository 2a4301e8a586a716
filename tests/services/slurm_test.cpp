// The sweep under Slurm, a real distributed engine, brought up here (munged with its own key
// and socket, slurmctld, slurmd; no systemd), the batch script of deploy/slurm submitted with
// sbatch on three nodes, each slurmd in its own network, UTS and mount namespace (its own
// hostname, address and /etc/hosts), slurmctld in a fourth, one munge for all. Results must be byte-identical to in process; a node cut off
// mid-job has its runs re-issued and nothing counts twice; a job cancelled mid-run resumes
// from the run log when submitted again.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <set>
#include <thread>

#include "support/echo_watch.h"
#include "support/netns.h"
#include "support/paths.h"
#include "support/subprocess.h"
#include "support/sweep_logs.h"
#include "support/sweeps.h"
#include "util/rng.h"

using namespace std::chrono_literals;
using updraft::test::read_file;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

using updraft::test::kBin;
const std::string kSource = UPDRAFT_SOURCE_DIR;

bool installed(const char* path) { return access(path, X_OK) == 0; }

/// What every cluster here shares in slurm.conf.
const char* kCommonConf =
    "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nSchedulerType=sched/builtin\n"
    "SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\nReturnToService=2\nMpiDefault=none\n"
    "JobCompType=jobcomp/none\nAccountingStorageType=accounting_storage/none\nKillWait=5\n";

/// munged with a key of our own and its own socket in `dir`/munge (the folder private to
/// root but its socket reachable).
std::unique_ptr<Subprocess> start_munge(const std::string& dir) {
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
  return std::make_unique<Subprocess>(std::vector<std::string>{
      "/usr/sbin/munged", "-F", "-f", "--socket=" + dir + "/munge/sock", "--key-file=" + dir + "/munge/key",
      "--log-file=" + dir + "/munge/log", "--pid-file=" + dir + "/munge/pid", "--seed-file=" + dir + "/munge/seed"});
}

/// Nothing of the jobs may outlive a test: an updraft process whose command line names the
/// test's folder is a failure (and is killed).
/// Each process's pid and command line (its arguments NUL-separated, as /proc holds them).
std::vector<std::pair<int, std::string>> processes() {
  std::vector<std::pair<int, std::string>> out;
  for (const auto& proc : fs::directory_iterator("/proc")) {
    const std::string pid = proc.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    out.emplace_back(std::stoi(pid), read_file(proc.path() / "cmdline"));
  }
  return out;
}

void expect_no_job_left(const std::string& folder) {
  for (auto [pid, cmdline] : processes()) {
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    if (cmdline.find(folder) != std::string::npos && cmdline.find("updraft") != std::string::npos) {
      ADD_FAILURE() << "left running: " << cmdline;
      kill(pid, SIGKILL);
    }
  }
}

/// The pids of the processes that run `exe` (their argv[0] ends with "/exe") with `folder` in
/// their command line: this test's jobs' processes (the cluster shares the test's pid
/// namespace), and not the sruns that started them.
std::vector<int> job_processes(const std::string& folder, const std::string& exe) {
  std::vector<int> pids;
  const std::string tail = "/" + exe;
  for (const auto& [pid, cmdline] : processes()) {
    const std::string argv0 = cmdline.substr(0, cmdline.find('\0'));
    if (argv0.size() >= tail.size() && argv0.compare(argv0.size() - tail.size(), tail.size(), tail) == 0 &&
        cmdline.find(folder) != std::string::npos)
      pids.push_back(pid);
  }
  return pids;
}

/// Polls `done` every `every` until it holds or `timeout` passes (for daemons and jobs that
/// offer no event to wait on but their command-line tools).
template <class Done>
bool eventually(Done&& done, std::chrono::seconds timeout, std::chrono::milliseconds every = 200ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(every);
  }
  return true;
}

/// Three slurmd nodes n1, n2, n3 and a slurmctld host "ctl", each in a network namespace of
/// its own (NetnsCluster: 10.<subnet>.0.1 for ctl, .2 .. .4 for the nodes, no multicast),
/// entered with nsenter (not `ip netns exec`, which remounts /sys without the cgroup tree
/// slurmd needs) and in new UTS and mount namespaces: its own hostname and an /etc/hosts
/// that names every host. munge is the machine's, reached by its socket's path.
class SlurmThreeNodes : public ::testing::Test {
 protected:
  static constexpr int kNodes = 3;

  void SetUp() override {
    std::string why;
    if (!updraft::test::NetnsCluster::available(&why)) GTEST_SKIP() << why;
    for (const char* p : {"/usr/sbin/munged", "/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/bin/sbatch",
                          "/usr/bin/nsenter", "/usr/bin/unshare"}) {
      ASSERT_TRUE(installed(p)) << p << " missing: scripts/setup installs slurm-wlm and munge (nsenter and unshare: util-linux)";
    }
    const std::string dir = tmp_.path();
    cluster_ = std::make_unique<updraft::test::NetnsCluster>(fmt::format("usl{}", getpid() % 100000), kNodes + 1,
                                                             60 + getpid() % 50, false);
    daemons_.push_back(start_munge(dir));
    ASSERT_TRUE(eventually([&] { return fs::exists(dir + "/munge/sock"); }, 20s)) << daemons_.back()->stderr_text();
    {
      std::ofstream hosts(dir + "/hosts");
      hosts << "127.0.0.1 localhost\n" << cluster_->ip(0) << " ctl\n";
      for (int n = 1; n <= kNodes; ++n) hosts << cluster_->ip(n) << " " << node(n) << "\n";
    }
    for (const char* d : {"state", "jobs"}) fs::create_directories(dir + "/" + d);
    for (int n = 1; n <= kNodes; ++n) fs::create_directories(dir + "/spool/" + node(n));
    conf_ = dir + "/slurm.conf";
    {
      std::ofstream conf(conf_);
      conf << "ClusterName=updraft3\nSlurmctldHost=ctl(" << cluster_->ip(0) << ")\nSlurmUser=root\nSlurmdUser=root\n"
           << "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" << dir << "/munge/sock\n"
           << "SlurmctldPort=6817\nSlurmdPort=6818\nStateSaveLocation=" << dir << "/state\nSlurmdSpoolDir=" << dir
           << "/spool/%n\nSlurmctldPidFile=" << dir << "/slurmctld.pid\nSlurmdPidFile=" << dir << "/slurmd-%n.pid\n"
           << kCommonConf;
      for (int n = 1; n <= kNodes; ++n) conf << "NodeName=" << node(n) << " NodeAddr=" << cluster_->ip(n) << " CPUs=2 State=UNKNOWN\n";
      conf << "PartitionName=debug Nodes=n[1-" << kNodes << "] Default=YES MaxTime=INFINITE State=UP\n";
    }
    env_ = {{"SLURM_CONF", conf_}};
    daemons_.push_back(std::make_unique<Subprocess>(on_host(0, "ctl", {"/usr/sbin/slurmctld", "-D", "-f", conf_}), env_));
    for (int n = 1; n <= kNodes; ++n) {
      daemons_.push_back(
          std::make_unique<Subprocess>(on_host(n, node(n), {"/usr/sbin/slurmd", "-D", "-f", conf_, "-N", node(n)}), env_));
    }
    ASSERT_TRUE(eventually(
        [&] {
          std::string out;
          return run_command(on_host(0, "ctl", {"/usr/bin/sinfo", "-h", "-o", "%D %t"}), &out, nullptr, 10s, env_) == 0 &&
                 out.find(fmt::format("{} idle", kNodes)) != std::string::npos;
        },
        60s))
        << daemons_[1]->stderr_text() << daemons_[2]->stderr_text();
    experiment_ = updraft::test::write_medium_experiment(dir, 3000);
  }

  void TearDown() override {
    if (!conf_.empty() && cluster_) {
      run_command(on_host(0, "ctl", {"/usr/bin/scancel", "--full", "--user=root"}), nullptr, nullptr, 10s, env_);
      EXPECT_TRUE(eventually([&] { return queue().empty(); }, 60s)) << "jobs left: " << queue();
    }
    daemons_.clear();  // SIGKILL to each daemon's group
    cluster_.reset();  // kills what is left in the namespaces (job steps), then removes them
    expect_no_job_left(tmp_.path());
  }

  static std::string node(int n) { return fmt::format("n{}", n); }

  /// argv run on host `h` (0: ctl) as `hostname`, with the cluster's /etc/hosts.
  std::vector<std::string> on_host(int h, const std::string& hostname, std::vector<std::string> argv) const {
    std::vector<std::string> out{"/usr/bin/nsenter", "--net=/run/netns/" + cluster_->ns(h), "/usr/bin/unshare", "--uts",
                                 "--mount", "/bin/sh", "-c",
                                 "hostname \"$0\" && mount --bind \"$1\" /etc/hosts && shift && exec \"$@\"", hostname,
                                 tmp_.path() + "/hosts"};
    out.insert(out.end(), argv.begin(), argv.end());
    return out;
  }

  std::string queue() {
    std::string out;
    run_command(on_host(0, "ctl", {"/usr/bin/squeue", "-h", "-o", "%i %T"}), &out, nullptr, 10s, env_);
    return out;
  }

  /// `sbatch -N 3` of the batch script from the repository root (on ctl); sbatch's exit code,
  /// or with `wait` the job's (0 when it completed with exit code 0). `env`: more variables
  /// for the job (",NAME=value..."); `options`: more sbatch options.
  int submit(const std::string& out_dir, bool wait, std::string* job_id, const std::string& env = "",
             const std::string& options = "") {
    std::vector<std::string> argv = on_host(
        0, "ctl",
        {"/bin/sh", "-c",
         "cd " + kSource + " && exec /usr/bin/sbatch --parsable -N " + std::to_string(kNodes) + " --output=" +
             tmp_.path() + "/jobs/%j.log --export=ALL,UPDRAFT_BIN=" + kBin + env + " " + options +
             " deploy/slurm/updraft-sweep.sbatch " + experiment_ + " " + out_dir});
    std::string out, err;
    const int rc = run_command(argv, &out, &err, 60s, env_);
    const std::string id = out.substr(0, out.find_first_of(";\n"));
    if (job_id) *job_id = id;
    if (rc != 0) ADD_FAILURE() << "sbatch: " << out << err;
    if (rc != 0 || !wait) return rc;
    // Not `sbatch --wait`: it polls after 2, 10, 42, 74 … s, so a job of 8 s took 42.
    std::string state;
    // (Every 500 ms: each look is five processes, beside a job of eighteen on two cores. The
    // job's record outlives it by MinJobAge, 300 s by default.)
    if (!eventually([&] { return !(state = final_state(id)).empty(); }, 600s, 500ms)) {
      ADD_FAILURE() << "job " << id << " still not finished: " << queue();
      return -1;
    }
    if (state == "COMPLETED ExitCode=0:0") return 0;
    ADD_FAILURE() << "job " << id << ": " << state;
    return 1;
  }

  /// "STATE ExitCode=N:S" of a job that has ended, "" while it has not.
  std::string final_state(const std::string& id) {
    std::string out;
    if (run_command(on_host(0, "ctl", {"/usr/bin/scontrol", "-o", "show", "job", id}), &out, nullptr, 10s, env_) != 0) {
      return "";
    }
    std::smatch state, code;
    if (!std::regex_search(out, state, std::regex("JobState=([A-Z_]+)")) ||
        !std::regex_search(out, code, std::regex("ExitCode=([0-9]+:[0-9]+)"))) {
      return "";
    }
    // (Slurm 22.05's job states; these may still go on to run.)
    static const std::set<std::string> kRunning{"PENDING",  "CONFIGURING", "RUNNING",      "COMPLETING", "SUSPENDED",
                                                "RESIZING", "REQUEUED",    "REQUEUE_HOLD", "REQUEUE_FED", "STAGE_OUT",
                                                "SIGNALING", "STOPPED"};
    return kRunning.count(state[1]) ? "" : state[1].str() + " ExitCode=" + code[1].str();
  }

  std::string job_log(const std::string& id) { return read_file(tmp_.path() + "/jobs/" + id + ".log"); }

  /// What a job submitted with kWatchedDomain's variable runs on, for watch_progress().
  static constexpr const char* kWatchedDomain = ",UPDRAFT_DOMAIN_ID=61";
  /// The job's farm's progress samples as `updraft echo` prints them on n1: a participant of
  /// the job's domain with the job's own unicast peers (the batch script's profile, made the
  /// same way: nodes n1 … n3, 6 + 6 participants per host, room the script leaves for a viewer).
  std::unique_ptr<updraft::test::EchoWatch> watch_progress() {
    const std::string profile = tmp_.path() + "/watch.xml";
    std::string err;
    EXPECT_EQ(run_command(on_host(1, node(1), {kBin + "/updraft", "dds-profile", "--peers", "n1,n2,n3",
                                               "--participants-per-host", "12", "--out", profile}),
                          nullptr, &err, 30s, env_),
              0)
        << err;
    return std::make_unique<updraft::test::EchoWatch>(
        on_host(1, node(1), {kBin + "/updraft", "echo", "sweep_progress", "--domain", "61", "--qos", profile}), env_);
  }
  static std::uint32_t runs_done(const nlohmann::json& p) { return p.value("runs_done", 0u); }
  static std::uint32_t workers_alive(const nlohmann::json& p) { return p.value("workers_alive", 0u); }
  std::string reference() { return updraft::test::in_process_results(experiment_, tmp_.path() + "/reference"); }

  /// The workers the job's farm saw join, by name, and the host each runs on (n1 ...).
  static std::map<std::string, std::string> workers(const std::string& log) {
    std::map<std::string, std::string> out;
    static const std::regex joined("worker (\\S+) \\(instance [0-9a-f]{24}\\) joined \\(pid \\d+ on (\\S+),");
    for (auto it = std::sregex_iterator(log.begin(), log.end(), joined); it != std::sregex_iterator(); ++it) {
      out[(*it)[1]] = (*it)[2];
    }
    return out;
  }
  static std::set<std::string> worker_hosts(const std::string& log) {
    std::set<std::string> hosts;
    for (const auto& [name, host] : workers(log)) hosts.insert(host);
    return hosts;
  }
  /// The log line that contains `needle`, or "".
  static std::string line_with(const std::string& log, const std::string& needle) {
    const auto at = log.find(needle);
    if (at == std::string::npos) return "";
    const auto from = log.rfind('\n', at);
    return log.substr(from == std::string::npos ? 0 : from + 1, log.find('\n', at) - (from == std::string::npos ? 0 : from + 1));
  }

  TempDir tmp_;
  std::unique_ptr<updraft::test::NetnsCluster> cluster_;
  std::string conf_;
  std::string experiment_;
  std::map<std::string, std::string> env_;
  std::vector<std::unique_ptr<Subprocess>> daemons_;
};

TEST_F(SlurmThreeNodes, ASweepOverThreeNodesIsByteIdenticalWithWorkersOnEveryNode) {
  // GIVEN three nodes, each with its own hostname and address
  // WHEN the batch script is submitted with sbatch -N 3
  const std::string out = tmp_.path() + "/sweep";
  std::string id;
  ASSERT_EQ(submit(out, true, &id), 0);
  // THEN the farm ran on the first node, every node's stages and workers joined, and the
  // results are in-process's
  const std::string log = job_log(id);
  EXPECT_THAT(log, ::testing::ContainsRegex("farm [^ ]+ \\(instance [0-9a-f]{24}\\) joined \\(pid [0-9]+ on n1,"));
  for (const char* stage : {"atmosphere", "glider"}) {
    for (int n = 1; n <= kNodes; ++n) {
      EXPECT_THAT(log, ::testing::ContainsRegex(fmt::format("{} {}-{}-n{} \\(instance [0-9a-f]{{24}}\\) joined \\(pid [0-9]+ on n{},",
                                                            stage, stage, id, n, n)));
    }
  }
  std::map<std::string, int> per_host;
  for (const auto& [name, host] : workers(log)) ++per_host[host];
  EXPECT_EQ(per_host, (std::map<std::string, int>{{"n1", 2}, {"n2", 2}, {"n3", 2}})) << log;
  EXPECT_TRUE(updraft::test::all_runs_in_intact(log, 21000)) << log;
  // Contributors (workers whose results counted) can be fewer than the workers started: the
  // farm starts once --await-workers joined or its await ran out (10 s; a loaded machine can
  // take longer to start them), and one that joins late may find every order taken.
  EXPECT_TRUE(updraft::test::swept_like_in_process(out, reference(), 2, 2 * kNodes));
}

TEST_F(SlurmThreeNodes, UnderDdsSecurityEveryNodesProcessesUseThatNodesIdentity) {
  // GIVEN a PKI with an identity per node (n1, n2, n3), on the file system all nodes see
  const std::string pki = tmp_.path() + "/pki";
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "pki", "init", pki, "--hosts", "n1,n2,n3"}, nullptr, &err), 0) << err;
  // WHEN the job runs secure, one worker per node
  const std::string out = tmp_.path() + "/sweep";
  std::string id;
  ASSERT_EQ(submit(out, true, &id, ",UPDRAFT_SECURITY=" + pki, "--ntasks-per-node=1"), 0);
  // THEN each process is secure as its own node (its hostname picks the identity) and the
  // results are in-process's
  const std::string log = job_log(id);
  EXPECT_THAT(line_with(log, "updraft-farm n1-"), HasSubstr("secure as " + pki + "/hosts/n1/farm/"));
  for (int n = 1; n <= kNodes; ++n) {
    for (const char* role : {"atmosphere", "glider"}) {
      EXPECT_THAT(line_with(log, fmt::format("updraft-{} {}-{}-n{}: instance", role, role, id, n)),
                  HasSubstr(fmt::format("secure as {}/hosts/n{}/{}/", pki, n, role)));
    }
  }
  const auto joined = workers(log);
  EXPECT_EQ(worker_hosts(log), (std::set<std::string>{"n1", "n2", "n3"})) << log;
  for (const auto& [name, host] : joined) {
    EXPECT_THAT(line_with(log, "updraft-worker " + name + ": instance"),
                HasSubstr("secure as " + pki + "/hosts/" + host + "/worker/"));
  }
  EXPECT_TRUE(updraft::test::all_runs_in_intact(log, 21000)) << log;
  // Contributors (workers whose results counted) can be fewer than the workers started: the
  // farm starts once --await-workers joined or its await ran out (10 s; a loaded machine can
  // take longer to start them), and one that joins late may find every order taken.
  EXPECT_TRUE(updraft::test::swept_like_in_process(out, reference(), 2, kNodes));
}

TEST_F(SlurmThreeNodes, ANodeCutOffMidJobHasItsRunsReissuedAndNothingCountsTwice) {
  const std::string out = tmp_.path() + "/sweep";
  std::string id;
  ASSERT_EQ(submit(out, false, &id, kWatchedDomain), 0);
  const auto progress = watch_progress();
  // (all six workers counted by the farm, a fifth of the sweep done)
  ASSERT_TRUE(progress->wait([](const auto& p) { return workers_alive(p) == 6 && runs_done(p) >= 21000 / 5; }, 120s))
      << progress->describe() << job_log(id);
  // WHEN n3's link is cut mid-job, long enough for its workers' leases to run out
  cluster_->link(3, false);
  ASSERT_TRUE(progress->wait([](const auto& p) { return workers_alive(p) == 4; }, 60s)) << progress->describe() << job_log(id);
  // (n3's workers: the farm says which host each joined from)
  const std::regex lost("worker (w" + id + "-\\d+) \\(instance [0-9a-f]{24}\\) lost \\(liveliness\\); re-issuing its \\d+ order");
  const auto n3_worker_lost = [&] {
    const std::string log = job_log(id);
    const auto hosts = workers(log);
    for (auto it = std::sregex_iterator(log.begin(), log.end(), lost); it != std::sregex_iterator(); ++it) {
      const auto h = hosts.find((*it)[1]);
      if (h != hosts.end() && h->second == "n3") return true;
    }
    return false;
  };
  // (the farm's decision, as it logged it: the lost ones were n3's)
  ASSERT_TRUE(eventually(n3_worker_lost, 30s)) << job_log(id);
  // ... and the others finish the sweep while n3 is still cut off (n3's workers held orders
  // at the cut, which only their re-issue lets finish; the sweep can end as soon as they are
  // re-issued, so what follows the loss is its end, not a count to outgrow)
  const auto finished = [](const nlohmann::json& p) { return runs_done(p) == 21000u; };
  ASSERT_TRUE(finished(progress->latest()) || progress->wait(finished, 120s))  // (the sample that counted 4 may be the last)
      << "the sweep did not finish without n3\n"
      << progress->describe() << job_log(id);
  // ... and brought back (the job's steps on n3 can only end once it is reachable)
  cluster_->link(3, true);
  ASSERT_TRUE(eventually([&] { return queue().empty(); }, 300s)) << queue() << job_log(id);
  // THEN its runs were done elsewhere, nothing counted twice, and the bytes are in-process's
  const std::string log = job_log(id);
  EXPECT_TRUE(updraft::test::all_runs_in_intact(log, 21000)) << log;
  EXPECT_EQ(read_file(out + "/results.pb"), reference());
}

TEST_F(SlurmThreeNodes, ACancelledJobResumesOnThreeNodesWhenSubmittedAgain) {
  const std::string out = tmp_.path() + "/sweep";
  std::string first;
  ASSERT_EQ(submit(out, false, &first, kWatchedDomain), 0);
  const auto progress = watch_progress();
  ASSERT_TRUE(progress->wait([](const auto& p) { return runs_done(p) >= 21000 / 5; }, 120s))
      << progress->describe() << job_log(first);
  // The job's workers stopped until the farm counts none: the cancel goes through slurmctld
  // and slurmd, which can take longer than the 3 s the rest of the sweep needs.
  const auto job_workers = job_processes(tmp_.path(), "updraft-worker");
  ASSERT_EQ(job_workers.size(), 6u);
  for (int pid : job_workers) kill(pid, SIGSTOP);
  ASSERT_TRUE(progress->wait([](const auto& p) { return workers_alive(p) == 0; }, 60s)) << progress->describe();
  EXPECT_LT(runs_done(progress->latest()), 21000u);
  // (Slurm sends the job's processes SIGCONT with its SIGTERM: the workers stay stopped until
  // the cancel reaches them)
  ASSERT_EQ(run_command(on_host(0, "ctl", {"/usr/bin/scancel", first}), nullptr, nullptr, 10s, env_), 0);
  const bool cancelled = eventually([&] { return queue().empty(); }, 60s);
  for (int pid : job_workers) kill(pid, SIGCONT);  // whatever is left, for the teardown
  ASSERT_TRUE(cancelled) << queue();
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
