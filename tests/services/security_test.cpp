// DDS-Security with real processes: the sweep under PKI-DH, Access-Permissions and
// AES-GCM-GMAC gives the same bytes; a participant without a certificate reads nothing and
// gets nothing counted; an authenticated one without the permission to write results
// cannot forge one; bad certificates are refused in one line before Fast DDS sees them.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include "support/farm_progress.h"
#include "support/paths.h"
#include "support/subprocess.h"
#include "support/sweep_logs.h"
#include "support/sweeps.h"

using namespace std::chrono_literals;
using updraft::host_name;
using updraft::test::FarmProgress;
using updraft::test::instance_in;
using updraft::test::shm_files;
using updraft::test::read_file;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

using updraft::test::kBin;

class Secure : public ::testing::Test {
 protected:
  /// GIVEN a PKI for this machine (made by `updraft pki init`) and the medium experiment
  void SetUp() override {
    shm_before_ = shm_files();
    pki_ = tmp_.path() + "/pki";
    std::string err;
    ASSERT_EQ(run_command({kBin + "/updraft", "pki", "init", pki_}, nullptr, &err), 0) << err;
    experiment_ = updraft::test::write_medium_experiment(tmp_.path(), 100);
  }
  void TearDown() override {
    for (auto& p : procs_) p->signal(SIGTERM);
    for (auto& p : procs_) {
      if (p->wait(30s) < 0) p->signal(SIGKILL);
    }
    procs_.clear();
    for (const auto& f : shm_files()) EXPECT_TRUE(shm_before_.count(f)) << "left in /dev/shm: " << f;
  }
  /// A service of the sweep, secure unless `plain`.
  /// `report_fd`: see Subprocess (a farm given --progress-fd).
  Subprocess& start(const std::string& exe, std::vector<std::string> extra = {}, bool plain = false, int report_fd = -1) {
    std::vector<std::string> argv{kBin + "/" + exe, experiment_, "--domain", std::to_string(domain_)};
    if (!plain) argv.insert(argv.end(), {"--security", pki_});
    argv.insert(argv.end(), extra.begin(), extra.end());
    procs_.push_back(std::make_unique<Subprocess>(argv, std::map<std::string, std::string>{}, report_fd));
    return *procs_.back();
  }
  Subprocess& echo(const std::string& topic, std::vector<std::string> extra) {
    std::vector<std::string> argv{kBin + "/updraft", "echo", topic, "--domain", std::to_string(domain_)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    procs_.push_back(std::make_unique<Subprocess>(argv));
    return *procs_.back();
  }
  /// The files of `role` on this host, as FOREIGN_SECURITY lists them.
  std::string files_of(const std::string& role) const {
    const std::string own = pki_ + "/hosts/" + host_name() + "/" + role + "/";
    return pki_ + "/identity_ca.pem," + own + "cert.pem," + own + "key.pem," + pki_ + "/permissions_ca.pem," + pki_ +
           "/governance.p7s," + own + "permissions.p7s";
  }
  /// Runs the foreign writer against the farm's, atmosphere's and glider's instances.
  int foreign(const std::string& mode, std::map<std::string, std::string> env, std::string& out, std::string& err,
              const std::string& farm_log, const std::string& atm_log, const std::string& glider_log) {
    env["FOREIGN_MATCH_S"] = "4";
    updraft::SpawnOptions o;
    Subprocess w({kBin + "/foreign_writer", mode, std::to_string(domain_), sweep_id_, "81", instance_in(farm_log),
                  instance_in(atm_log), instance_in(glider_log), "3", "7"},
                 env);
    const int rc = w.wait(90s);
    out = w.stdout_text();
    err = w.stderr_text();
    return rc;
  }
  std::string reference() { return updraft::test::in_process_results(experiment_, tmp_.path() + "/reference"); }
  struct Sweep {
    Subprocess& farm;
    Subprocess& atmosphere;
    Subprocess& glider;
  };
  /// A secure farm, atmosphere and glider, up and waiting for a worker: the farm's progress
  /// (from its progress pipe) counts the atmosphere and the glider alive. Not read by a
  /// participant of the test's: that would be one more secure participant, with handshakes
  /// of its own that may hang and renew participants, which is what these tests count.
  Sweep start_secure_sweep() {
    Subprocess& farm = start("updraft-farm", {"--out", tmp_.path() + "/dds", "--no-plots", "--progress-fd",
                                              std::to_string(FarmProgress::kFd)},
                             false, FarmProgress::kFd);
    Subprocess& atm = start("updraft-atmosphere");
    Subprocess& glider = start("updraft-glider");
    FarmProgress progress(farm);
    EXPECT_TRUE(progress.wait([](const auto& p) { return p.atmospheres_alive() == 1 && p.gliders_alive() == 1; }, 60s))
        << progress.describe() << "\n"
        << farm.stderr_text() << atm.stderr_text() << glider.stderr_text();
    return {farm, atm, glider};
  }
  static std::string sweep_id_in(const std::string& log) {
    std::smatch m;
    return std::regex_search(log, m, std::regex("\\(sweep (s-[0-9a-f]{16})\\)")) ? m[1].str() : "";
  }
  void wait_logged(Subprocess& p, const std::string& text) {
    ASSERT_TRUE(p.wait_for_stderr([&](const std::string& e) { return e.find(text) != std::string::npos; }, 60s))
        << "waited for: " << text << "\n"
        << p.stderr_text();
  }

  TempDir tmp_;
  std::string pki_;
  std::string experiment_;
  std::string sweep_id_;
  int domain_ = 205;
  std::set<std::string> shm_before_;
  std::vector<std::unique_ptr<Subprocess>> procs_;
};

TEST_F(Secure, UpdraftRunSecureGivesTheInProcessBytes) {
  // WHEN the sweep runs with every process under DDS-Security, its PKI made on the way
  domain_ = 206;
  const std::string out = tmp_.path() + "/secure";
  procs_.push_back(std::make_unique<Subprocess>(std::vector<std::string>{
      kBin + "/updraft", "run", experiment_, "--secure", "--workers", "2", "--out", out, "--no-plots", "--domain",
      std::to_string(domain_)}));
  Subprocess& run = *procs_.back();
  const int rc = run.wait(180s);
  const std::string err = run.stderr_text();
  ASSERT_EQ(rc, 0) << err << "\nfarm:\n" << read_file(out + ".logs/farm.log") << "\natmosphere:\n"
                   << read_file(out + ".logs/atmosphere-1.log") << "\nglider:\n" << read_file(out + ".logs/glider-1.log");
  // THEN the bytes are the in-process sweep's
  EXPECT_THAT(err, HasSubstr("made a PKI for this machine in " + out + ".pki"));
  EXPECT_TRUE(fs::exists(out + ".pki/hosts/" + host_name() + "/worker/cert.pem"));
  // At least one worker; both, unless one's handshake with the glider never completed (Fast
  // DDS 2.9.1, see README "Security") and the farm routed around it. Sharing over workers is
  // the plain EqualityTest's to show.
  EXPECT_TRUE(updraft::test::swept_like_in_process(out, reference(), 1, 2));
}

TEST_F(Secure, WithoutACertificateNothingIsReadAndNothingWrittenCounts) {
  // GIVEN a secure farm, atmosphere and glider, waiting for a worker
  auto [farm, atm, glider] = start_secure_sweep();
  sweep_id_ = sweep_id_in(farm.stderr_text());
  ASSERT_FALSE(sweep_id_.empty());
  // WHEN a subscriber with its certificate and a plain one read the progress, and a plain
  // Fast DDS program tries to write garbage and a forged result
  Subprocess& plain = echo("sweep_progress", {});
  Subprocess& subscriber = echo("sweep_progress", {"--count", "8", "--security", pki_});
  std::string out, err;
  EXPECT_EQ(foreign("garbage", {}, out, err, farm.stderr_text(), atm.stderr_text(), glider.stderr_text()), 1) << err;
  EXPECT_THAT(err, HasSubstr("no updraft readers matched"));
  // THEN the subscriber reads the progress (8 samples over 2 s), the plain reader nothing
  ASSERT_EQ(subscriber.wait(60s), 0) << subscriber.stderr_text();
  EXPECT_THAT(subscriber.stdout_text(), HasSubstr("\"sweep_id\":\"" + sweep_id_ + "\""));
  plain.signal(SIGTERM);
  plain.wait(30s);
  EXPECT_EQ(plain.stdout_text(), "") << "a reader without a certificate got samples";
  // ... and with a secure worker the sweep ends with the in-process bytes, nothing dropped
  // (nothing of the foreign writer's even reached the farm)
  // Two workers: a pair whose handshake never completes (Fast DDS 2.9.1, about one secure
  // start in ten) is routed around by the farm after one order timeout.
  start("updraft-worker", {"--name", "w1"});
  start("updraft-worker", {"--name", "w2"});
  ASSERT_EQ(farm.wait(120s), 0) << farm.stderr_text();  // a hung pair costs one order timeout (30 s)
  EXPECT_THAT(farm.stderr_text(), HasSubstr("0 integrity errors, 0 samples dropped"));
  EXPECT_EQ(read_file(tmp_.path() + "/dds/results.pb"), reference());
}

TEST_F(Secure, AHandshakeThatNeverEndsIsLeftBehindWithANewParticipant) {
  // GIVEN a secure farm, atmosphere and glider, and a secure participant (the subscriber's
  // identity) that announces itself, sends none of its handshake messages, and then stops
  // dead: its handshake with each of them never ends, as a pair under Fast DDS 2.9.1 now
  // and then does
  domain_ = 209;
  auto [farm, atm, glider] = start_secure_sweep();
  procs_.push_back(std::make_unique<Subprocess>(std::vector<std::string>{kBin + "/foreign_writer", "freeze", std::to_string(domain_)},
                                                std::map<std::string, std::string>{{"FOREIGN_SECURITY", files_of("subscriber")}}));
  Subprocess& frozen = *procs_.back();
  ASSERT_TRUE(frozen.wait_for_stderr([](const std::string& e) { return e.find("freezing") != std::string::npos; }, 30s))
      << frozen.stderr_text();
  std::smatch m;
  const std::string frozen_log = frozen.stderr_text();
  ASSERT_TRUE(std::regex_search(frozen_log, m, std::regex("participant ([0-9a-f]{24}) announced"))) << frozen_log;
  const std::string stalled = "handshake with participant " + m[1].str() + " has not finished, nor any other of ours";
  const std::string renewal = "(Fast DDS 2.9.1 leaves some pairs hanging): starting again with a new participant";
  // THEN each of them, about 2.4 s (or 3 s, by the pair's tie-break) after its last handshake
  // ended with no word from the frozen peer, makes itself a new participant (a new
  // instance), for that peer, and goes on
  for (Subprocess* p : {&farm, &atm, &glider}) {
    wait_logged(*p, stalled);
    wait_logged(*p, renewal);
  }
  // AND the sweep, with two secure workers, ends with the in-process bytes: the farm's new
  // instance resumed from its run log and the others joined it
  start("updraft-worker", {"--name", "w1"});
  start("updraft-worker", {"--name", "w2"});
  ASSERT_EQ(farm.wait(120s), 0) << farm.stderr_text();
  EXPECT_EQ(read_file(tmp_.path() + "/dds/results.pb"), reference());
  const std::string log = farm.stderr_text();
  const auto count = [&log](const std::string& text) {
    std::size_t n = 0;
    for (auto at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++n;
    return n;
  };
  // One participant before the stalled handshake, one after it (its new participant never
  // hears of the stopped peer), and one more for any pair of the sweep's own that Fast DDS
  // left hanging meanwhile (about one secure start in ten)
  EXPECT_EQ(count(stalled), 1u) << log;
  EXPECT_EQ(count(": instance "), 1 + count(renewal)) << log;
  frozen.signal(SIGKILL);  // it cannot take a SIGTERM while stopped
}

TEST_F(Secure, AnAuthenticatedParticipantWithoutTheRightToWriteResultsCannotForgeOne) {
  domain_ = 207;
  auto [farm, atm, glider] = start_secure_sweep();
  sweep_id_ = sweep_id_in(farm.stderr_text());
  std::string out, err;
  // WHEN a program with the subscriber's identity and permissions tries to write a plausible
  // result (and orders and air): its own access control refuses the writers
  EXPECT_EQ(foreign("forge", {{"FOREIGN_SECURITY", files_of("subscriber")}}, out, err, farm.stderr_text(),
                    atm.stderr_text(), glider.stderr_text()),
            3)
      << err;
  EXPECT_THAT(err, HasSubstr("writer refused: run_results work_orders air_samples"));
  // ... and one with a worker's identity that presents no permissions (access control off
  // on its side) is authenticated but not let in: nothing of ours matches it
  EXPECT_EQ(foreign("forge", {{"FOREIGN_SECURITY", files_of("worker")}, {"FOREIGN_SECURITY_PLUGINS", "auth,crypto"}}, out,
                    err, farm.stderr_text(), atm.stderr_text(), glider.stderr_text()),
            1)
      << err;
  EXPECT_THAT(err, HasSubstr("no updraft readers matched"));
  // THEN the sweep, finished by a real worker, counted no forged result
  // Two workers: a pair whose handshake never completes (Fast DDS 2.9.1, about one secure
  // start in ten) is routed around by the farm after one order timeout.
  start("updraft-worker", {"--name", "w1"});
  start("updraft-worker", {"--name", "w2"});
  ASSERT_EQ(farm.wait(120s), 0) << farm.stderr_text();  // a hung pair costs one order timeout (30 s)
  EXPECT_THAT(farm.stderr_text(), HasSubstr("0 integrity errors, 0 samples dropped"));
  EXPECT_EQ(read_file(tmp_.path() + "/dds/results.pb"), reference());
}

TEST_F(Secure, UnderRos2NamesTheDetectionsReachASubscriberWithItsCertificate) {
  // GIVEN a secure live flight whose detector publishes under ROS 2's names (rt/updraft/...)
  domain_ = 210;
  const std::string quick = UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto";
  Subprocess& reader = echo("detections", {"--ros-naming", "--count", "3", "--security", pki_});
  std::vector<Subprocess*> services;
  for (const auto& argv : {std::vector<std::string>{kBin + "/updraft-detector", "--method", "netto", "--ros-naming"},
                           std::vector<std::string>{kBin + "/updraft-atmosphere", "--live"},
                           std::vector<std::string>{kBin + "/updraft-glider", "--live"}}) {
    auto full = argv;
    full.insert(full.begin() + 1, quick);
    full.insert(full.end(), {"--domain", std::to_string(domain_), "--security", pki_});
    procs_.push_back(std::make_unique<Subprocess>(full));
    services.push_back(procs_.back().get());
  }
  // THEN the detector may write them there, and a reader with the subscriber's identity reads them
  ASSERT_EQ(reader.wait(90s), 0) << reader.stderr_text() << "\ndetector:\n" << services[0]->stderr_text();
  EXPECT_THAT(reader.stdout_text(), HasSubstr("\"aircraft_id\":\"g1\""));
  EXPECT_THAT(services[0]->stderr_text(), HasSubstr("ROS 2 naming: detections on topic rt/updraft/detections"));
}

TEST_F(Secure, BadCertificatesAreRefusedInOneLineNamingTheFile) {
  domain_ = 208;
  const std::string host = host_name();
  std::string err;
  // An expired worker certificate (issued 10 days ago for 1 day)
  ASSERT_EQ(run_command({kBin + "/updraft", "pki", "issue", pki_, "--role", "worker", "--days", "1", "--backdate-days", "10"},
                        nullptr, &err),
            0)
      << err;
  Subprocess& expired = start("updraft-worker");
  EXPECT_EQ(expired.wait(60s), 2);
  EXPECT_THAT(expired.stderr_text(), HasSubstr("hosts/" + host + "/worker/cert.pem: refused against " + pki_ +
                                               "/identity_ca.pem: certificate has expired, not after"));
  EXPECT_THAT(expired.stderr_text(), ::testing::Not(HasSubstr("Cannot create participant")));
  // A certificate of another PKI's CA
  const std::string other = tmp_.path() + "/other";
  ASSERT_EQ(run_command({kBin + "/updraft", "pki", "init", other}, nullptr, &err), 0) << err;
  for (const char* f : {"cert.pem", "key.pem"}) {
    fs::copy_file(other + "/hosts/" + host + "/glider/" + f, pki_ + "/hosts/" + host + "/glider/" + f,
                  fs::copy_options::overwrite_existing);
  }
  Subprocess& foreign_ca = start("updraft-glider");
  EXPECT_EQ(foreign_ca.wait(60s), 2);
  EXPECT_THAT(foreign_ca.stderr_text(), HasSubstr("hosts/" + host + "/glider/cert.pem: refused against"));
  EXPECT_THAT(foreign_ca.stderr_text(), HasSubstr("unable to get local issuer certificate"));
  // `updraft pki check` says the same before anything starts, and passes a good one.
  std::string out;
  EXPECT_EQ(run_command({kBin + "/updraft", "pki", "check", pki_, "--role", "glider"}, &out, &err), 2);
  EXPECT_THAT(err, HasSubstr("unable to get local issuer certificate"));
  EXPECT_EQ(run_command({kBin + "/updraft", "pki", "check", pki_, "--role", "farm"}, &out, &err), 0) << err;
  EXPECT_THAT(out, HasSubstr("good for role farm"));
  // Security with a Discovery Server is refused: Fast DDS 2.9.1 cannot do it.
  procs_.push_back(std::make_unique<Subprocess>(
      std::vector<std::string>{kBin + "/updraft-farm", experiment_, "--domain", "208", "--security", pki_},
      std::map<std::string, std::string>{{"ROS_DISCOVERY_SERVER", "127.0.0.1:11811"}}));
  EXPECT_EQ(procs_.back()->wait(60s), 2);
  EXPECT_THAT(procs_.back()->stderr_text(), HasSubstr("DDS-Security does not work with a Discovery Server"));
}

}  // namespace
