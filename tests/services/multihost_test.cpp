// The distributed sweep across hosts: three Linux network namespaces on a bridge (host A:
// the farm; host B: atmosphere, glider and a worker; host C: a worker), with each kind of
// discovery a cluster uses: multicast (with host C's link cut mid-sweep and restored),
// unicast from initial peers with multicast off (the profile made by `updraft dds-profile`),
// and a Fast DDS Discovery Server (BACKUP) killed and restarted mid-sweep, a worker joining
// through the restarted server and a glider stopped past its lease coming back. Results must be byte-identical to in process.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <regex>
#include <set>
#include <thread>

#include "support/echo_watch.h"
#include "support/farm_progress.h"
#include "support/netns.h"
#include "support/paths.h"
#include "support/subprocess.h"
#include "support/sweep_logs.h"
#include "support/sweeps.h"

using namespace std::chrono_literals;
using updraft::test::contributors;
using updraft::test::EchoWatch;
using updraft::test::FarmProgress;
using updraft::test::NetnsCluster;
using updraft::test::read_file;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

using updraft::test::kBin;
constexpr int kA = 0, kB = 1, kC = 2;

class MultiHost : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!NetnsCluster::available(&why)) GTEST_SKIP() << why;
    for (const auto& e : fs::directory_iterator("/dev/shm")) shm_before_.insert(e.path().filename());
    experiment_ = updraft::test::write_medium_experiment(tmp_.path(), 3000);  // 21 000 runs
    total_ = 7 * 3000;
  }

  void make_cluster(bool multicast, int subnet) {
    cluster_ = std::make_unique<NetnsCluster>(fmt_prefix(), 3, subnet, multicast);
  }

  static std::string fmt_prefix() { return "ud" + std::to_string(getpid() % 100000); }

  /// `report_fd`: see Subprocess (a farm given --progress-fd).
  Subprocess& start(int host, const std::string& exe, std::vector<std::string> extra,
                    std::map<std::string, std::string> env = {}, int report_fd = -1) {
    std::vector<std::string> argv{kBin + "/" + exe, experiment_};
    argv.insert(argv.end(), extra.begin(), extra.end());
    env.emplace("UPDRAFT_DOMAIN_ID", "7");
    procs_.push_back(std::make_unique<Subprocess>(cluster_->in(host, argv), env, report_fd));
    return *procs_.back();
  }

  /// Farm on A; atmosphere, glider and worker b1 on B; worker c1 on C.
  /// The glider is `glider_` afterwards.
  Subprocess& start_sweep(const std::vector<std::string>& extra, const std::map<std::string, std::string>& env = {}) {
    std::vector<std::string> farm_args{"--out", out(), "--no-plots", "--await-workers", "2"};
    farm_args.insert(farm_args.end(), extra.begin(), extra.end());
    Subprocess& farm = start(kA, "updraft-farm", farm_args, env);
    start(kB, "updraft-atmosphere", extra, env);
    glider_ = &start(kB, "updraft-glider", extra, env);
    auto with = [&](std::vector<std::string> v) {
      v.insert(v.end(), extra.begin(), extra.end());
      return v;
    };
    start(kB, "updraft-worker", with({"--name", "b1"}), env);
    start(kC, "updraft-worker", with({"--name", "c1"}), env);
    return farm;
  }

  std::string reference() { return updraft::test::in_process_results(experiment_, tmp_.path() + "/reference"); }

  /// The farm's progress samples as they reach a reader on host `host` (the test's own
  /// participant cannot reach the hosts' network).
  std::unique_ptr<EchoWatch> watch_progress(int host, std::map<std::string, std::string> env = {}) {
    return std::make_unique<EchoWatch>(cluster_->in(host, {kBin + "/updraft", "echo", "sweep_progress", "--domain", "7"}),
                                       std::move(env));
  }
  static std::uint32_t runs_done(const nlohmann::json& p) { return p.value("runs_done", 0u); }
  static std::uint32_t workers_alive(const nlohmann::json& p) { return p.value("workers_alive", 0u); }

  std::string out() const { return tmp_.path() + "/dds"; }

  void TearDown() override {
    for (auto& p : procs_) p->signal(SIGTERM);
    for (auto& p : procs_) {
      if (p->wait(20s) < 0) p->signal(SIGKILL);
    }
    procs_.clear();
    cluster_.reset();
    // UDP only everywhere (the Discovery Server too): nothing may be left in /dev/shm.
    for (const auto& e : fs::directory_iterator("/dev/shm")) {
      EXPECT_TRUE(shm_before_.count(e.path().filename())) << "left in /dev/shm: " << e.path();
    }
  }

  TempDir tmp_;
  Subprocess* glider_ = nullptr;
  std::set<std::string> shm_before_;
  std::string experiment_;
  int total_ = 0;
  std::unique_ptr<NetnsCluster> cluster_;
  std::vector<std::unique_ptr<Subprocess>> procs_;
};

TEST_F(MultiHost, MulticastDiscoveryAcrossThreeHostsSurvivesALinkCut) {
  make_cluster(true, 71);
  Subprocess& farm = start_sweep({});
  const auto progress = watch_progress(kA);
  // (both workers counted by the farm, a fifth of the sweep done)
  ASSERT_TRUE(progress->wait([&](const auto& p) { return workers_alive(p) == 2 && runs_done(p) >= total_ / 5u; }, 120s))
      << progress->describe() << farm.stderr_text();
  // WHEN host C's link is cut mid-sweep, long enough for its worker's lease to run out
  cluster_->link(kC, false);
  ASSERT_TRUE(progress->wait([&](const auto& p) { return workers_alive(p) == 1; }, 60s))
      << progress->describe() << farm.stderr_text();
  // ... and B's worker finishes the sweep while C is still cut off (c1 held orders at the cut,
  // which only their re-issue lets finish; the sweep can end soon after, so its end is what
  // is waited for, not a count to outgrow)
  const auto finished = [&](const nlohmann::json& p) { return runs_done(p) == static_cast<std::uint32_t>(total_); };
  ASSERT_TRUE(finished(progress->latest()) || progress->wait(finished, 120s))  // (the sample that counted 1 may be the last)
      << "the sweep did not finish without host C\n"
      << progress->describe() << farm.stderr_text();
  // ... and brought back
  cluster_->link(kC, true);
  ASSERT_EQ(farm.wait(300s), 0) << farm.stderr_text();
  // THEN c1 had joined from host C, its lost orders were re-issued, the results are
  // in-process's, nothing counted twice, both hosts' workers counted
  const std::string log = farm.stderr_text();
  EXPECT_THAT(log, ::testing::ContainsRegex("worker c1 \\(instance [0-9a-f]{24}\\) joined \\(pid [0-9]+ on "));
  EXPECT_THAT(log, ::testing::ContainsRegex("worker c1 \\(instance [0-9a-f]{24}\\) lost \\(liveliness\\); re-issuing its "
                                            "[0-9]+ order\\(s\\), [1-9][0-9]* unfinished runs"));
  EXPECT_TRUE(updraft::test::all_runs_in_intact(log, 21000)) << log;
  EXPECT_TRUE(updraft::test::swept_like_in_process(out(), reference(), 2, 2));
}

TEST_F(MultiHost, UnicastDiscoveryFromAHostListWithMulticastOff) {
  make_cluster(false, 72);
  // Multicast really is off on every host.
  for (int h : {kA, kB, kC}) {
    std::string link;
    ASSERT_EQ(run_command(cluster_->in(h, {"/usr/sbin/ip", "link", "show", "eth0"}), &link, nullptr), 0);
    EXPECT_THAT(link, ::testing::Not(HasSubstr("MULTICAST"))) << link;
  }
  const std::string profile = tmp_.path() + "/unicast.xml";
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "dds-profile", "--peers",
                         cluster_->ip(kA) + "," + cluster_->ip(kB) + "," + cluster_->ip(kC), "--out", profile},
                        nullptr, &err),
            0)
      << err;
  Subprocess& farm = start_sweep({"--qos", profile});
  ASSERT_EQ(farm.wait(300s), 0) << farm.stderr_text();
  EXPECT_TRUE(updraft::test::swept_like_in_process(out(), reference(), 2, 2));
}

TEST_F(MultiHost, ADiscoveryServerRestartedMidSweepIntroducesANewWorkerAndTakesBackAGliderStoppedPastItsLease) {
  make_cluster(false, 73);  // no multicast: the server is the only way to discover
  const std::string server_dir = tmp_.path() + "/server";
  fs::create_directories(server_dir);
  const std::string address = cluster_->ip(kA) + ":11811";
  // A BACKUP server keeps what it knew in a file in its folder and reloads it on restart
  // (a plain one restarted after SIGKILL does not re-match, eProsima/Fast-DDS#2534).
  auto start_server = [&]() -> Subprocess& {
    procs_.push_back(std::make_unique<Subprocess>(cluster_->in(
        kA, {"/bin/sh", "-c", "cd " + server_dir + " && exec fast-discovery-server -i 0 -l " + cluster_->ip(kA) +
                                  " -p 11811 -b -x " + std::string(UPDRAFT_SOURCE_DIR) + "/deploy/dds/discovery_server.xml"})));
    return *procs_.back();
  };
  Subprocess* server = &start_server();
  ASSERT_TRUE(server->wait_for_stdout([](const std::string& o) { return o.find("Server is running") != std::string::npos; },
                                      30s))
      << server->stdout_text() << server->stderr_text();
  const std::map<std::string, std::string> client{{"ROS_DISCOVERY_SERVER", address}};
  Subprocess& farm = start_sweep({}, client);
  const auto progress = watch_progress(kA, client);
  ASSERT_TRUE(progress->wait([&](const auto& p) { return workers_alive(p) == 2 && runs_done(p) > 0; }, 120s))
      << progress->describe() << farm.stderr_text();
  // The sweep is held while the server restarts and the new worker joins: its only glider
  // is stopped, so no run can finish (however fast the machine) until it goes on.
  glider_->signal(SIGSTOP);
  const auto stopped_at = std::chrono::steady_clock::now();
  ASSERT_TRUE(progress->wait([&](const auto& p) { return p.value("gliders_alive", 1u) == 0; }, 30s))
      << progress->describe() << farm.stderr_text();
  // WHEN the server is killed and started again mid-sweep
  server->signal(SIGKILL);
  server->wait(10s);
  server = &start_server();
  ASSERT_TRUE(server->wait_for_stdout([](const std::string& o) { return o.find("Server is running") != std::string::npos; },
                                      30s))
      << server->stdout_text();
  // ... and a new worker joins on host C, which only the restarted server can introduce
  Subprocess& late = start(kC, "updraft-worker", {"--name", "c2"}, client);
  ASSERT_TRUE(progress->wait([&](const auto& p) { return workers_alive(p) == 3; }, 60s))
      << progress->describe() << farm.stderr_text();
  EXPECT_LT(runs_done(progress->latest()), total_) << "the sweep was not held";
  // ... and the glider stays stopped past its participant's lease (10 s: every peer has
  // forgotten it) and the server's (20 s, Fast DDS's default), the fault itself: woken, it
  // dropped the server, and under Fast DDS 2.9.1 never registered again (the farm waited
  // for a glider for ever) until it made a new participant.
  std::this_thread::sleep_until(stopped_at + 21s);
  glider_->signal(SIGCONT);
  ASSERT_EQ(farm.wait(300s), 0) << farm.stderr_text() << "the glider's log:\n" << glider_->stderr_text();
  // THEN the new worker got work, the sweep finished, and the results are in-process's
  late.signal(SIGTERM);
  ASSERT_EQ(late.wait(30s), 0);
  std::smatch m;
  const std::string log = late.stderr_text();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("worker c2: (\\d+) runs done"))) << log;
  EXPECT_GT(std::stoi(m[1]), 0);
  EXPECT_TRUE(updraft::test::swept_like_in_process(out(), reference(), 3, 3));
}

}  // namespace

namespace {

/// Secure at scale: a sweep whose processes all run under DDS-Security with the identity of
/// their own host, spread over the three hosts and discovered by unicast from the list that
/// `updraft dds-profile --peers` writes (multicast off). `workers` per host: host A also runs
/// the farm, host B the atmosphere and the glider. Returns the seconds from the first start
/// until the farm had seen every process join.
class SecureAtScale : public MultiHost {
 protected:
  /// `join_bound`: how long every process may take to join; the sweep then has 120 s.
  double secure_sweep(const std::array<int, 3>& workers, const std::string& out_dir, std::chrono::seconds join_bound) {
    const std::string pki = tmp_.path() + "/pki";
    if (!fs::exists(pki)) {
      std::string err;
      EXPECT_EQ(run_command({kBin + "/updraft", "pki", "init", pki, "--hosts", "host-a,host-b,host-c"}, nullptr, &err), 0)
          << err;
      EXPECT_EQ(run_command({kBin + "/updraft", "dds-profile", "--peers",
                             cluster_->ip(kA) + "," + cluster_->ip(kB) + "," + cluster_->ip(kC), "--out", profile()},
                            nullptr, &err),
                0)
          << err;
    }
    const char* hosts[] = {"host-a", "host-b", "host-c"};
    const auto with = [&](int host, std::vector<std::string> v) {
      v.insert(v.end(), {"--qos", profile(), "--security", pki, "--security-host", hosts[host]});
      return v;
    };
    const int total_workers = workers[0] + workers[1] + workers[2];
    const auto t0 = std::chrono::steady_clock::now();
    Subprocess& farm = start(kA, "updraft-farm",
                             with(kA, {"--out", out_dir, "--no-plots", "--await-workers", std::to_string(total_workers),
                                       "--await-s", std::to_string(join_bound.count()), "--progress-fd",
                                       std::to_string(FarmProgress::kFd)}),
                             {}, FarmProgress::kFd);
    FarmProgress progress(farm);
    start(kB, "updraft-atmosphere", with(kB, {}));
    start(kB, "updraft-glider", with(kB, {}));
    for (int host : {kA, kB, kC}) {
      for (int i = 0; i < workers[static_cast<std::size_t>(host)]; ++i) {
        start(host, "updraft-worker", with(host, {"--name", std::string(1, static_cast<char>('a' + host)) + std::to_string(i)}));
      }
    }
    // The farm holds the work until every worker is alive (or `join_bound` has passed): on a
    // slow machine the secure handshakes of 30 take 50 s, and with the default 10 s the
    // sweep could end before the last worker joined, so the test would never see it join.
    // Every worker, the atmosphere and the glider alive, as the farm's progress counts them
    // (read from its progress pipe: no participant of the test's own could join this secure
    // domain inside the namespaces). The bounds keep a stalled start a failure with the logs,
    // inside ctest's own timeout.
    const bool all_joined = progress.wait(
        [&](const auto& p) {
          return p.workers_alive() == static_cast<std::uint32_t>(total_workers) && p.atmospheres_alive() == 1 &&
                 p.gliders_alive() == 1;
        },
        join_bound);
    const double matched_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto logs = [&] {
      std::string all;
      for (auto& p : procs_) all += p->stderr_text();
      return all;
    };
    EXPECT_TRUE(all_joined) << progress.describe() << "\n" << farm.stderr_text();
    const int farm_rc = all_joined ? farm.wait(120s) : -1;
    EXPECT_EQ(farm_rc, 0) << farm.stderr_text();
    if (farm_rc == 0) {
      EXPECT_TRUE(updraft::test::swept_like_in_process(out_dir, reference(), 2, total_workers));
    }
    // Each process did its work under its own host's identity.
    EXPECT_THAT(farm.stderr_text(), HasSubstr("secure as " + pki + "/hosts/host-a/farm/"));
    EXPECT_THAT(procs_.back()->stderr_text(), HasSubstr("secure as " + pki + "/hosts/host-c/worker/"));
    for (auto& p : procs_) {
      if (p->running()) p->signal(SIGTERM);
    }
    for (auto& p : procs_) p->wait(30s);
    // Participants renewed for a handshake that looked stalled, over all processes.
    const std::string all = logs();
    int renewed = 0;
    for (auto at = all.find("starting again with a new participant"); at != std::string::npos;
         at = all.find("starting again with a new participant", at + 1))
      ++renewed;
    renewals_.push_back(renewed);
    procs_.clear();
    return matched_s;
  }
  std::vector<int> renewals_;
  std::string profile() const { return tmp_.path() + "/unicast.xml"; }
};

TEST_F(SecureAtScale, ThirtySecureParticipantsOverThreeHostsWithTheirOwnIdentitiesGiveTheInProcessBytes) {
  make_cluster(false, 73);
  experiment_ = updraft::test::write_medium_experiment(tmp_.path(), 100);  // 700 runs: every worker gets some
  // 10 participants, then 30: the farm and workers on A, the atmosphere, the glider and
  // workers on B, workers on C
  // Bounds: both runs and their shutdowns within ctest's 600 s.
  const double ten_s = secure_sweep({3, 2, 3}, tmp_.path() + "/ten", 60s);
  const double thirty_s = secure_sweep({9, 8, 10}, tmp_.path() + "/thirty", 150s);
  RecordProperty("matched_10_s", std::to_string(ten_s));
  RecordProperty("matched_30_s", std::to_string(thirty_s));
  std::printf("secure participants over three hosts, until the farm saw every one join: 10 in %.1f s, 30 in %.1f s; "
              "participants renewed for a stalled handshake: %d and %d\n",
              ten_s, thirty_s, renewals_[0], renewals_[1]);
  // A storm renews 50 ... 200 participants (each leaving every peer one more handshake);
  // pairs that really hang (about one in a hundred) renew a few.
  EXPECT_LE(renewals_[1], 30) << "a renewal storm among 30 secure participants";
}

}  // namespace
