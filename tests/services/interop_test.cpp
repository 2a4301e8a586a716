// Other DDS vendors and tools, for real: Eclipse Cyclone DDS programs in C, built here from
// our IDL with Cyclone's own idlc, talking to updraft's Fast DDS processes. A Cyclone
// reader receives the detections of `updraft live`, under plain and ROS 2 names; a Cyclone
// writer's flight states become detections that `updraft echo` prints; under DDS-Security, a
// Cyclone reader holding our subscriber's identity (Cyclone's own security plugins) reads
// them under ROS 2's names, and one without a certificate reads nothing. Everything runs
// inside a network namespace of the test's own (multicast discovery stays in it).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "experiment/config.h"
#include "experiment/run.h"
#include "learning/classifier.h"
#include "support/netns.h"
#include "support/paths.h"
#include "support/subprocess.h"
#include "util/units.h"

using namespace std::chrono_literals;
using updraft::test::NetnsCluster;
using updraft::test::read_file;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;
using ::testing::HasSubstr;

namespace {

using updraft::test::kBin;
using updraft::test::kQuick;

class Interop : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!NetnsCluster::available(&why)) GTEST_SKIP() << why;
    cluster_ = std::make_unique<NetnsCluster>("ui" + std::to_string(getpid() % 100000), 1, 74, true);
  }
  void TearDown() override {
    for (auto& p : procs_) p->signal(SIGTERM);
    for (auto& p : procs_) {
      if (p->wait(20s) < 0) p->signal(SIGKILL);
    }
    procs_.clear();
    cluster_.reset();
  }
  Subprocess& start(std::vector<std::string> argv, std::map<std::string, std::string> env = {}) {
    procs_.push_back(std::make_unique<Subprocess>(cluster_->in(0, std::move(argv)), std::move(env)));
    return *procs_.back();
  }
  std::string quick_at_real_time_factor(int factor) {
    std::string text = read_file(kQuick);
    text.replace(text.find("real_time_factor: 0"), 19, "real_time_factor: " + std::to_string(factor));
    text.replace(text.find("../aircraft/"), 12, UPDRAFT_SOURCE_DIR "/deploy/aircraft/");
    const std::string path = tmp_.path() + "/quick-rt.textproto";
    std::ofstream(path) << text;
    return path;
  }
  void live_to_cyclone(bool ros) {
    // GIVEN a Cyclone DDS reader waiting for detections
    // Two gliders, 2000 steps each, a detection for each full 8-state window.
    const int expected = 2 * (2000 - 8 + 1);
    Subprocess& reader = start({kBin + "/cyclone_detections_reader", "9", std::to_string(expected), ros ? "--ros" : ""});
    // WHEN `updraft live` flies two gliders through the known thermal (20 x real time)
    std::vector<std::string> live{kBin + "/updraft", "live", quick_at_real_time_factor(20), "--gliders", "2", "--out",
                                  tmp_.path() + "/live", "--domain", "9", "--no-plots", "--method", "neuron"};
    if (ros) live.push_back("--ros-naming");
    Subprocess& run = start(live);
    // THEN the Cyclone reader gets them: both gliders, and the thermal called rising
    ASSERT_EQ(reader.wait(180s), 0) << reader.stderr_text() << run.stderr_text();
    EXPECT_EQ(run.wait(180s), 0) << run.stderr_text();
    const std::string lines = reader.stdout_text();
    EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), expected);
    for (const char* glider : {"g1", "g2"}) {
      const std::regex rising(std::string(glider) + " t=[0-9.]+ s rising");
      const std::regex other(std::string(glider) + " t=[0-9.]+ s (uncertain|sinking)");
      EXPECT_TRUE(std::regex_search(lines, rising)) << glider << " never called the thermal rising";
      EXPECT_TRUE(std::regex_search(lines, other)) << glider << " called everything rising";
    }
  }

  TempDir tmp_;
  std::unique_ptr<NetnsCluster> cluster_;
  std::vector<std::unique_ptr<Subprocess>> procs_;
};

TEST_F(Interop, ACycloneReaderGetsTheDetectionsOfUpdraftLive) { live_to_cyclone(false); }

TEST_F(Interop, ACycloneReaderGetsThemUnderRos2Names) { live_to_cyclone(true); }

TEST_F(Interop, ACycloneWritersFlightStatesBecomeDetectionsThatEchoPrints) {
  // GIVEN a model of the quick sweep and a detector running it
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "sweep", "--in-process", kQuick, "--out", tmp_.path() + "/q", "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  const std::string model_path = tmp_.path() + "/q/model.pb";
  const auto model = updraft::learning::load_checkpoint(model_path);
  // ... and what the aircraft measures at the model's angle of attack: 2 s of sink, then 2 s
  // of lift, at 10 Hz, computed by the physics library into a CSV for the Cyclone writer
  const auto spec = updraft::experiment::load_experiment(kQuick);
  const double alpha_rad = updraft::deg_to_rad(model.provenance.alpha_deg);
  const auto still = updraft::physics::steady_glide(spec.aircraft, alpha_rad, {}, 0.0);
  const updraft::physics::SensorModel sensors(spec.aircraft, spec.noise);
  updraft::Rng rng(1);
  const std::string csv = tmp_.path() + "/states.csv";
  {
    std::ofstream out(csv);
    for (int k = 0; k < 40; ++k) {
      const double w = k < 20 ? -1.5 : 1.5;
      const auto m = sensors.measure(updraft::physics::in_air(still, {w, 0.0}), rng);
      out << fmt::format("c1,{},{},0,500,{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                         (k + 1) * 100000, 10.0 * k, m.airspeed_m_s, m.horizontal_airspeed_m_s, m.ground_speed_m_s,
                         m.vertical_speed_m_s, m.alpha_rad, m.lift_to_drag, m.glide_angle_rad, m.flight_path_angle_rad);
    }
  }
  Subprocess& detector = start({kBin + "/updraft-detector", kQuick, "--method", "neuron", "--model", model_path, "--domain", "9"});
  const std::size_t expected = 40 - model.classifier.spec.window + 1;
  // (echo reads TRANSIENT_LOCAL: detections written before it matched reach it too)
  Subprocess& echo = start({kBin + "/updraft", "echo", "detections", "--domain", "9", "--count", std::to_string(expected)});
  // WHEN a Cyclone DDS program publishes them
  std::string out;
  ASSERT_EQ(run_command(cluster_->in(0, {kBin + "/cyclone_flight_writer", "9", csv}), &out, &err, 90s), 0) << err;
  EXPECT_THAT(err, HasSubstr("wrote 40 flight states"));
  // THEN the detector turned every full window into a detection, sink then lift, and
  // `updraft echo` printed them as JSON lines
  ASSERT_EQ(echo.wait(60s), 0) << echo.stderr_text() << detector.stderr_text();
  const std::string json = echo.stdout_text();
  EXPECT_EQ(static_cast<std::size_t>(std::count(json.begin(), json.end(), '\n')), expected);
  EXPECT_THAT(json, HasSubstr("\"aircraft_id\":\"c1\""));
  EXPECT_THAT(json, HasSubstr("\"time_us\":4000000,"));
  EXPECT_THAT(json, ::testing::ContainsRegex("\"time_us\":1000000,[^}]*\"verdict\":0"));  // sinking, window all sink
  EXPECT_THAT(json, ::testing::ContainsRegex("\"time_us\":4000000,[^}]*\"verdict\":2"));  // rising, window all lift
  detector.signal(SIGTERM);
  ASSERT_EQ(detector.wait(30s), 0);
  EXPECT_THAT(detector.stderr_text(), HasSubstr(fmt::format("published {} detections and 0 thermal estimates; dropped 0", expected)));
}

TEST_F(Interop, WithTypeInformationAnnouncedCycloneSeesNothingWhileFastDdsReadersDo) {
  // Why announcing type information is off by default: Cyclone DDS 0.10 refuses every
  // endpoint whose discovery data carries it (pid 75, TYPE_INFORMATION), so it matches none.
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "sweep", "--in-process", kQuick, "--out", tmp_.path() + "/q", "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  Subprocess& cyclone = start({kBin + "/cyclone_detections_reader", "9", "1", "--timeout-s", "8"});
  Subprocess& echo = start({kBin + "/updraft", "echo", "detections", "--domain", "9", "--count", "1"},
                           {{"UPDRAFT_ANNOUNCE_TYPES", "1"}});
  // A detector that announces types, fed by a glider flying the quick route.
  start({kBin + "/updraft-detector", kQuick, "--method", "neuron", "--model", tmp_.path() + "/q/model.pb", "--domain", "9"},
        {{"UPDRAFT_ANNOUNCE_TYPES", "1"}});
  start({kBin + "/updraft-atmosphere", kQuick, "--live", "--domain", "9"}, {{"UPDRAFT_ANNOUNCE_TYPES", "1"}});
  start({kBin + "/updraft-glider", kQuick, "--live", "--domain", "9"}, {{"UPDRAFT_ANNOUNCE_TYPES", "1"}});
  EXPECT_EQ(echo.wait(60s), 0) << echo.stderr_text();
  EXPECT_THAT(echo.stdout_text(), HasSubstr("\"aircraft_id\":\"g1\""));
  EXPECT_EQ(cyclone.wait(60s), 1) << cyclone.stdout_text();
  EXPECT_THAT(cyclone.stderr_text(), HasSubstr("no detection for 8 s (0 of 1)"));
  EXPECT_THAT(cyclone.stderr_text(), ::testing::Not(HasSubstr("matched")));
}

TEST_F(Interop, UnderDdsSecurityACycloneReaderWithoutACertificateSeesNothing) {
  // GIVEN a live flight with every process under DDS-Security (netto detector: no model)
  const std::string pki = tmp_.path() + "/pki";
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "pki", "init", pki}, nullptr, &err), 0) << err;
  Subprocess& cyclone = start({kBin + "/cyclone_detections_reader", "9", "1", "--timeout-s", "8"});
  Subprocess& echo = start({kBin + "/updraft", "echo", "detections", "--domain", "9", "--count", "3", "--security", pki});
  for (const auto& argv : {std::vector<std::string>{kBin + "/updraft-detector", kQuick, "--method", "netto"},
                           std::vector<std::string>{kBin + "/updraft-atmosphere", kQuick, "--live"},
                           std::vector<std::string>{kBin + "/updraft-glider", kQuick, "--live"}}) {
    auto full = argv;
    full.insert(full.end(), {"--domain", "9", "--security", pki});
    start(full);
  }
  // THEN a subscriber with its certificate reads detections, the Cyclone reader none, and
  // it matched no writer at all (the secure ones do not let it in)
  ASSERT_EQ(echo.wait(90s), 0) << echo.stderr_text();
  EXPECT_THAT(echo.stdout_text(), HasSubstr("\"aircraft_id\":\"g1\""));
  EXPECT_EQ(cyclone.wait(60s), 1) << cyclone.stdout_text();
  EXPECT_THAT(cyclone.stderr_text(), HasSubstr("no detection for 8 s (0 of 1)"));
  EXPECT_THAT(cyclone.stderr_text(), ::testing::Not(HasSubstr("matched")));
  EXPECT_EQ(cyclone.stdout_text(), "");
}

TEST_F(Interop, UnderDdsSecurityACycloneWriterWithoutACertificateGetsNothingDetected) {
  // GIVEN a secure detector (netto: no model), and what the aircraft measures in lift, as in
  // the plain test above
  const std::string pki = tmp_.path() + "/pki";
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "pki", "init", pki}, nullptr, &err), 0) << err;
  const auto spec = updraft::experiment::load_experiment(kQuick);
  const auto still = updraft::physics::steady_glide(spec.aircraft, 0.0, {}, 0.0);
  const updraft::physics::SensorModel sensors(spec.aircraft, spec.noise);
  updraft::Rng rng(1);
  const std::string csv = tmp_.path() + "/states.csv";
  {
    std::ofstream out(csv);
    for (int k = 0; k < 40; ++k) {
      const auto m = sensors.measure(updraft::physics::in_air(still, {1.5, 0.0}), rng);
      out << fmt::format("c1,{},{},0,500,{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                         (k + 1) * 100000, 10.0 * k, m.airspeed_m_s, m.horizontal_airspeed_m_s, m.ground_speed_m_s,
                         m.vertical_speed_m_s, m.alpha_rad, m.lift_to_drag, m.glide_angle_rad, m.flight_path_angle_rad);
    }
  }
  Subprocess& detector = start({kBin + "/updraft-detector", kQuick, "--method", "netto", "--domain", "9", "--security", pki});
  ASSERT_TRUE(detector.wait_for_stderr([](const std::string& e) { return e.find("secure as") != std::string::npos; }, 30s))
      << detector.stderr_text();
  // WHEN a Cyclone DDS program without a certificate publishes them (it waits for a reader
  // to match, and none of ours does)
  std::string out;
  EXPECT_EQ(run_command(cluster_->in(0, {kBin + "/cyclone_flight_writer", "9", csv, "8"}), &out, &err, 90s), 1) << err;
  EXPECT_THAT(err, HasSubstr("no reader matched in 8 s"));
  // THEN the detector took none of them: no detection, nothing even refused
  detector.signal(SIGTERM);
  ASSERT_EQ(detector.wait(30s), 0);
  EXPECT_THAT(detector.stderr_text(), HasSubstr("published 0 detections and 0 thermal estimates; dropped 0 flight states"));
}

/// Cyclone DDS's security plugins as Debian installs them (libddsc0debian), or "".
std::string cyclone_security_plugins() {
  for (const char* dir : {"/usr/lib/x86_64-linux-gnu/libddsc0debian", "/usr/lib/aarch64-linux-gnu/libddsc0debian"}) {
    if (std::filesystem::exists(std::string(dir) + "/libdds_security_auth.so")) return dir;
  }
  return "";
}

/// A Cyclone DDS configuration that holds this host's `role` identity of our PKI (Cyclone's
/// own authentication, access control and crypto plugins), written to `path`.
std::string cyclone_security_config(const std::string& pki, const std::string& role, const std::string& path) {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  const std::string id = pki + "/hosts/" + host + "/" + role;
  std::ofstream(path) << "<CycloneDDS><Domain id=\"any\"><Security>\n"
                      << "<Authentication><Library path=\"dds_security_auth\" initFunction=\"init_authentication\" "
                         "finalizeFunction=\"finalize_authentication\"/>\n"
                      << "<IdentityCA>file:" << pki << "/identity_ca.pem</IdentityCA>\n"
                      << "<IdentityCertificate>file:" << id << "/cert.pem</IdentityCertificate>\n"
                      << "<PrivateKey>file:" << id << "/key.pem</PrivateKey></Authentication>\n"
                      << "<AccessControl><Library path=\"dds_security_ac\" initFunction=\"init_access_control\" "
                         "finalizeFunction=\"finalize_access_control\"/>\n"
                      << "<PermissionsCA>file:" << pki << "/permissions_ca.pem</PermissionsCA>\n"
                      << "<Governance>file:" << pki << "/governance.p7s</Governance>\n"
                      << "<Permissions>file:" << id << "/permissions.p7s</Permissions></AccessControl>\n"
                      << "<Cryptographic><Library path=\"dds_security_crypto\" initFunction=\"init_crypto\" "
                         "finalizeFunction=\"finalize_crypto\"/></Cryptographic>\n"
                      << "</Security></Domain></CycloneDDS>\n";
  return path;
}

TEST_F(Interop, UnderDdsSecurityACycloneReaderWithTheSubscribersIdentityGetsThemUnderRos2Names) {
  const std::string plugins = cyclone_security_plugins();
  if (plugins.empty()) GTEST_SKIP() << "Cyclone DDS's security plugins (libddsc0debian) are not installed";
  // GIVEN a secure live flight whose detector publishes under ROS 2's names, and a Cyclone
  // DDS reader configured with our PKI's subscriber identity of this host (Cyclone's own
  // authentication, access control and crypto plugins, no code of ours)
  const std::string pki = tmp_.path() + "/pki";
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "pki", "init", pki}, nullptr, &err), 0) << err;
  const std::string config = cyclone_security_config(pki, "subscriber", tmp_.path() + "/cyclone-security.xml");
  Subprocess& cyclone = start({kBin + "/cyclone_detections_reader", "9", "3", "--ros", "--timeout-s", "60"},
                              {{"CYCLONEDDS_URI", "file://" + config}, {"LD_LIBRARY_PATH", plugins}});
  Subprocess* detector = nullptr;
  for (const auto& argv : {std::vector<std::string>{kBin + "/updraft-detector", kQuick, "--method", "netto", "--ros-naming"},
                           std::vector<std::string>{kBin + "/updraft-atmosphere", kQuick, "--live"},
                           std::vector<std::string>{kBin + "/updraft-glider", kQuick, "--live"}}) {
    auto full = argv;
    full.insert(full.end(), {"--domain", "9", "--security", pki});
    Subprocess& p = start(full);
    if (!detector) detector = &p;
  }
  // THEN it authenticates, is let in by the permissions, and reads the detections
  ASSERT_EQ(cyclone.wait(90s), 0) << cyclone.stderr_text() << "\ndetector:\n" << detector->stderr_text();
  EXPECT_THAT(cyclone.stderr_text(), HasSubstr("matched 1 writer"));
  const std::string lines = cyclone.stdout_text();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 3) << lines;
  EXPECT_TRUE(std::regex_search(lines, std::regex("g1 t=[0-9.]+ s (rising|uncertain|sinking)"))) << lines;
  EXPECT_THAT(detector->stderr_text(), HasSubstr("ROS 2 naming: detections on topic rt/updraft/detections"));
}

TEST_F(Interop, UnderDdsSecurityACycloneParticipantWithAGlidersIdentityMayNotReadTheDetections) {
  const std::string plugins = cyclone_security_plugins();
  if (plugins.empty()) GTEST_SKIP() << "Cyclone DDS's security plugins (libddsc0debian) are not installed";
  // GIVEN a Cyclone DDS program authenticated as a glider of this host, whose permissions grant
  // no subscription to the detections
  const std::string pki = tmp_.path() + "/pki";
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "pki", "init", pki}, nullptr, &err), 0) << err;
  const std::string config = cyclone_security_config(pki, "glider", tmp_.path() + "/cyclone-glider.xml");
  // WHEN it asks for a reader of rt/updraft/detections
  std::string out;
  const int rc = run_command(cluster_->in(0, {kBin + "/cyclone_detections_reader", "9", "1", "--ros", "--timeout-s", "5"}), &out,
                             &err, 60s, {{"CYCLONEDDS_URI", "file://" + config}, {"LD_LIBRARY_PATH", plugins}});
  // THEN Cyclone's own access control refuses it (the same files let the subscriber in, above)
  EXPECT_EQ(rc, 1) << err;
  EXPECT_THAT(err, HasSubstr("cannot create the reader"));
  EXPECT_EQ(out, "");
}

}  // namespace
