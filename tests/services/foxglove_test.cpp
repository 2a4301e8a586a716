// Foxglove and MCAP for real: `updraft live --foxglove`, `updraft bridge --foxglove`,
// `updraft record` and `updraft play` as processes on loopback, checked by clients written
// elsewhere: Foxglove's own WebSocket client (@foxglove/ws-protocol over `ws`) decoding the
// advertised OMG IDL with @foxglove/omgidl-serialization, and MCAP's own reader (@mcap/core)
// validating CRCs and indexes (tests/node; scripts/setup installs them from the lock file).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <fmt/format.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <thread>
#include <nlohmann/json.hpp>
#include <regex>

#include "dds/catalogue.h"
#include "dds/participant.h"
#include "dds/pubsub.h"
#include "dds/topics.h"
#include "mcap/mcap.h"
#include "support/cdr.h"
#include "support/paths.h"
#include "support/subprocess.h"

using namespace std::chrono_literals;
using nlohmann::json;
using updraft::test::read_file;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

using updraft::test::kBin;
using updraft::test::kQuick;
const std::string kNodeDir = UPDRAFT_SOURCE_DIR "/tests/node";

class FoxgloveAndMcap : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(updraft::find_on_path("node").empty()) << "no node on PATH: scripts/setup installs nodejs";
    ASSERT_TRUE(fs::exists(kNodeDir + "/node_modules/@foxglove/ws-protocol"))
        << "tests/node/node_modules is missing: scripts/setup installs it (npm ci)";
  }
  void TearDown() override {
    for (auto& p : procs_) {
      if (p->running()) p->signal(SIGTERM);
    }
    for (auto& p : procs_) {
      if (p->wait(20s) < 0) p->signal(SIGKILL);
    }
    procs_.clear();
  }
  Subprocess& start(std::vector<std::string> argv) {
    procs_.push_back(std::make_unique<Subprocess>(std::move(argv)));
    return *procs_.back();
  }
  /// Until a recorder on `domain` is subscribed: its reader of T, the last of its topics it
  /// makes a reader for (they are made in order), matched a writer of the test's own (which
  /// writes nothing, so nothing of it is recorded).
  template <class T>
  static bool wait_recording(int domain) {
    updraft::dds::Participant probe(domain, updraft::dds::resolve_profiles_file(""), "recorder-probe");
    updraft::dds::Writer<T> writer(probe);
    return writer.wait_for_readers(1, 30s);
  }
  /// The ws:// address a bridge logged once it listened (it was given port 0).
  static std::string url_of(Subprocess& p) {
    std::string url;
    const std::regex re("(ws://127\\.0\\.0\\.1:[0-9]+)");
    EXPECT_TRUE(p.wait_for_stderr(
        [&](const std::string& e) {
          std::smatch m;
          if (!std::regex_search(e, m, re)) return false;
          url = m[1];
          return true;
        },
        120s))
        << p.stderr_text();
    return url;
  }
  /// Runs a node script of tests/node and parses the one JSON line it prints.
  static json node(std::vector<std::string> args, std::chrono::seconds timeout = 200s) {
    args.insert(args.begin(), updraft::find_on_path("node"));
    args[1] = kNodeDir + "/" + args[1];
    std::string out, err;
    const int rc = run_command(args, &out, &err, timeout);
    EXPECT_EQ(rc, 0) << args[1] << ": " << err;
    const json j = json::parse(out, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << out << err;
    return j;
  }
  std::vector<std::string> live(int domain, const std::string& out, std::vector<std::string> more = {},
                                const char* real_time_factor = "10") const {
    std::vector<std::string> argv{kBin + "/updraft", "live", kQuick, "--domain", std::to_string(domain), "--no-plots",
                                  "--real-time-factor", real_time_factor, "--out", out};
    argv.insert(argv.end(), more.begin(), more.end());
    return argv;
  }
  TempDir dir_;
  std::vector<std::unique_ptr<Subprocess>> procs_;
};

TEST_F(FoxgloveAndMcap, TheLiveFlightReachesFoxglovesOwnClientDecodedFromItsIdl) {
  // GIVEN a live flight serving Foxglove on a free port, its detector ArduSoar's thermal EKF
  // (which also publishes its estimates of the thermal), at 20 x real time: 200 s of flight
  // in 10 s, the thermal reached after about 7
  auto& flight = start(live(220, dir_.path() + "/live", {"--foxglove", "0", "--method", "ekf"}, "20"));
  const std::string url = url_of(flight);
  ASSERT_FALSE(url.empty());
  // WHEN Foxglove's own client subscribes to the DDS topics and the derived channels, and a
  // second one unsubscribes from the detections after 5
  auto second = std::async(std::launch::async, [&] {
    return node({"foxglove_client.js", url, "11", "updraft/detections", "--unsubscribe-after", "5"});
  });
  const json seen = node({"foxglove_client.js", url, "11",
                          "updraft/detections,updraft/thermals,updraft/live/flight_states,updraft/live/thermal_field,"
                          "/updraft/location,/updraft/scene"});
  const json unsubscribed = second.get();
  // THEN every topic is advertised with the schema Foxglove needs to decode it
  const auto& adv = seen["advertised"];
  ASSERT_TRUE(adv.contains("updraft/detections")) << seen.dump();
  EXPECT_EQ(adv["updraft/detections"]["encoding"], "cdr");
  EXPECT_EQ(adv["updraft/detections"]["schemaEncoding"], "omgidl");
  EXPECT_EQ(adv["updraft/detections"]["schemaName"], "updraft::msg::ThermalDetection");
  EXPECT_EQ(adv["/updraft/location"]["schemaName"], "foxglove.LocationFix");
  EXPECT_EQ(adv["/updraft/scene"]["schemaName"], "foxglove.SceneUpdate");
  // AND what arrives decodes to the flight: detections of g1 by the EKF ...
  const auto& t = seen["topics"];
  for (const char* topic : {"updraft/detections", "updraft/thermals", "updraft/live/flight_states",
                            "updraft/live/thermal_field", "/updraft/location", "/updraft/scene"}) {
    ASSERT_TRUE(t.contains(topic)) << topic << " never advertised: " << seen.dump().substr(0, 1000);
  }
  ASSERT_GE(t["updraft/detections"]["count"].get<int>(), 10) << seen.dump();
  const auto& d = t["updraft/detections"]["last"];
  EXPECT_EQ(d["aircraft_id"], "g1");
  EXPECT_GE(d["verdict"].get<int>(), 0);
  EXPECT_LE(d["verdict"].get<int>(), 2);
  EXPECT_LT(std::abs(d["output"].get<double>()), 1.0);
  EXPECT_NEAR(d["confidence"].get<double>(), std::abs(d["output"].get<double>()), 1e-12);
  EXPECT_THAT(d["model_id"].get<std::string>(), HasSubstr("ekf"));
  // ... its estimates of the thermal ...
  ASSERT_GE(t["updraft/thermals"]["count"].get<int>(), 1) << seen.dump().substr(0, 2000);
  const auto& e = t["updraft/thermals"]["last"];
  EXPECT_EQ(e["aircraft_id"], "g1");
  EXPECT_EQ(e["method"], "ekf");
  EXPECT_GT(e["radius_m"].get<double>(), 0.0);
  EXPECT_EQ(e["covariance"].size(), 16u);
  // ... flight states that move ...
  ASSERT_GE(t["updraft/live/flight_states"]["count"].get<int>(), 10);
  const auto& f0 = t["updraft/live/flight_states"]["first"];
  const auto& f1 = t["updraft/live/flight_states"]["last"];
  EXPECT_GT(f1["time_us"].get<double>(), f0["time_us"].get<double>());
  EXPECT_NE(f1["x_m"].get<double>(), f0["x_m"].get<double>());
  EXPECT_GT(f1["airspeed_m_s"].get<double>(), 3.0);
  // ... fixes on the map near the origin (the flight stays within 5 km of it) ...
  ASSERT_GE(t["/updraft/location"]["count"].get<int>(), 10);
  const auto& fix = t["/updraft/location"]["last"];
  EXPECT_EQ(fix["frame_id"], "g1");
  EXPECT_NEAR(fix["latitude"].get<double>(), 53.7716, 0.05);
  EXPECT_NEAR(fix["longitude"].get<double>(), 20.4197, 0.08);
  EXPECT_GT(fix["altitude"].get<double>(), 0.0);
  // ... and a scene whose thermal is the truth's, and whose glider has a track
  ASSERT_GE(t["updraft/live/thermal_field"]["count"].get<int>(), 1);
  ASSERT_GE(t["/updraft/scene"]["count"].get<int>(), 2);
  const auto& field = t["updraft/live/thermal_field"]["last"];
  const auto& entities = t["/updraft/scene"]["last"]["entities"];
  ASSERT_EQ(entities.size(), 2u) << entities.dump();
  EXPECT_EQ(entities[0]["id"], "thermals");
  ASSERT_EQ(entities[0]["cylinders"].size(), field["x_m"].size());
  EXPECT_DOUBLE_EQ(entities[0]["cylinders"][0]["pose"]["position"]["x"].get<double>(), field["x_m"][0].get<double>());
  EXPECT_DOUBLE_EQ(entities[0]["cylinders"][0]["size"]["x"].get<double>(), 2 * field["radius_m"][0].get<double>());
  EXPECT_EQ(entities[1]["id"], "glider/g1");
  EXPECT_GE(entities[1]["lines"][0]["points"].size(), 2u);
  ASSERT_EQ(entities[1]["spheres"].size(), 2u);  // the glider, and the EKF's estimate
  EXPECT_GT(entities[1]["spheres"][1]["size"]["x"].get<double>(), 0.0);  // (of an estimate at the scene's time)
  // AND the client that unsubscribed got no detection after it did
  EXPECT_GE(unsubscribed["topics"]["updraft/detections"]["count"].get<int>(), 5) << unsubscribed.dump();
  EXPECT_EQ(unsubscribed["topics"]["updraft/detections"]["after_unsubscribe"].get<int>(), 0) << unsubscribed.dump();
  // (counted from the server's answer to a request sent right after the unsubscribe)
  EXPECT_THAT(unsubscribed["status"].dump(), HasSubstr("getParameters")) << unsubscribed.dump();
  EXPECT_EQ(flight.wait(240s), 0) << flight.stderr_text();
}

TEST_F(FoxgloveAndMcap, AClientThatSendsGarbageOrReadsTooSlowlyIsDroppedAndTheOthersAreStillServed) {
  // GIVEN a bridge that drops a client with more than 2 MiB waiting, over a flight of 20
  // gliders at 10 x real time, some 1 MB/s to each client (netto: no model to train first).
  // The bound is some 2 s of the flight. With 512 kB (by my estimate 0.7 s with the
  // kernel's buffers) the well-behaved client was dropped once in the sanitizer stage, likely
  // while it stalled decoding its first messages on two busy cores; the client that stops for
  // 16 s passes 2 MiB within a few seconds, even at half the rate.
  auto& bridge = start({kBin + "/updraft", "bridge", "--foxglove", "0", "--domain", "221", "--client-backlog-bytes", "2097152"});
  const std::string url = url_of(bridge);
  ASSERT_FALSE(url.empty());
  start(live(221, dir_.path() + "/live", {"--gliders", "20", "--method", "netto"}));
  // WHEN one client sends garbage, one stops reading for 16 s from its first message, and one
  // behaves (for 18 s from its first)
  auto garbage = std::async(std::launch::async, [&] { return node({"misbehaving_client.js", url, "garbage"}); });
  auto slow = std::async(std::launch::async, [&] { return node({"misbehaving_client.js", url, "slow", "16"}); });
  const json good = node({"foxglove_client.js", url, "18", "updraft/live/flight_states,/updraft/location"});
  // THEN the first two are closed with a policy violation that says why ...
  const json g = garbage.get(), s = slow.get();
  EXPECT_EQ(g["close_code"], 1008) << g.dump();
  EXPECT_THAT(g["close_reason"].get<std::string>(), HasSubstr("not JSON"));
  // (a client that does not read is cut without a close frame, which would wait behind its
  // backlog: it sees the connection end abnormally)
  EXPECT_EQ(s["close_code"], 1006) << s.dump();
  // ... and the one that behaved was served all along (20 gliders at 10 Hz, 10 x real time,
  // for its 18 s: up to 36 000 states)
  EXPECT_GT(good["topics"]["updraft/live/flight_states"]["count"].get<int>(), 1000) << good.dump().substr(0, 500);
  EXPECT_GT(good["topics"]["/updraft/location"]["count"].get<int>(), 1000);
  EXPECT_FALSE(good.contains("closed"));
  // AND the bridge's memory stayed bounded
  const std::string status = read_file("/proc/" + std::to_string(bridge.pid()) + "/status");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(status, m, std::regex("VmHWM:\\s+([0-9]+) kB")));
  // (a loose bound: ASan's shadow memory and quarantine add several hundred MB of their own)
#if defined(__SANITIZE_ADDRESS__) || defined(__has_feature)
#if defined(__SANITIZE_ADDRESS__) || __has_feature(address_sanitizer)
  constexpr long kPeakBound_kB = 1024 * 1024;
#else
  constexpr long kPeakBound_kB = 400 * 1024;
#endif
#else
  constexpr long kPeakBound_kB = 400 * 1024;
#endif
  EXPECT_LT(std::stol(m[1]), kPeakBound_kB) << "peak resident " << m[1] << " kB";
  bridge.signal(SIGINT);
  EXPECT_EQ(bridge.wait(20s), 0);
  EXPECT_THAT(bridge.stderr_text(), HasSubstr("not JSON"));
  EXPECT_THAT(bridge.stderr_text(), HasSubstr("reads too slowly"));
  EXPECT_THAT(bridge.stderr_text(), HasSubstr("dropped 2"));
}

/// Every message of `topic` in an MCAP file, as our reader hands them over.
std::vector<updraft::mcap::Message> messages_of(const std::string& path, const std::string& topic,
                                                updraft::mcap::Scan* scan = nullptr) {
  std::map<std::uint16_t, std::string> topics;
  std::vector<updraft::mcap::Message> out;
  const auto s = updraft::mcap::read(path, {{},
                                            [&](const updraft::mcap::Channel& c) { topics[c.id] = c.topic; },
                                            [&](const updraft::mcap::Message& m) {
                                              if (topics[m.channel_id] == topic) out.push_back(m);
                                            }});
  if (scan) *scan = s;
  return out;
}

TEST_F(FoxgloveAndMcap, ARecordedFlightIsReadByMcapsOwnReaderAndPlaysBackAsTheSameSamples) {
  const std::string file = dir_.path() + "/flight.mcap";
  // GIVEN a live flight recorded until SIGINT
  auto& recorder = start({kBin + "/updraft", "record", file, "--domain", "222"});
  ASSERT_TRUE(wait_recording<updraft::sweep::SweepProgress>(222)) << recorder.stderr_text();  // catalogue order
  auto& flight = start(live(222, dir_.path() + "/live"));
  ASSERT_EQ(flight.wait(240s), 0) << flight.stderr_text();
  recorder.signal(SIGINT);
  ASSERT_EQ(recorder.wait(30s), 0) << recorder.stderr_text();
  // WHEN MCAP's own indexed reader reads it (summary CRC, chunk CRCs, message indexes)
  const json read = node({"read_mcap.js", file});
  updraft::mcap::Scan scan;
  const auto detections = messages_of(file, "updraft/detections", &scan);
  EXPECT_EQ(scan.error, "");
  // THEN it finds what our reader finds, decoded from the file's own IDL
  ASSERT_GT(detections.size(), 100u);
  EXPECT_EQ(read["statistics"].get<std::uint64_t>(), scan.messages);
  EXPECT_EQ(read["chunks"].get<std::uint64_t>(), scan.chunks);
  const auto& rd = read["topics"]["updraft/detections"];
  EXPECT_EQ(rd["count"].get<std::size_t>(), detections.size());
  EXPECT_EQ(rd["schema"], "updraft::msg::ThermalDetection");
  updraft::msg::ThermalDetection last;
  ASSERT_TRUE(updraft::dds::decode_cdr(detections.back().data, last));
  EXPECT_EQ(rd["last"]["time_us"].get<std::uint64_t>(), last.time_us());
  EXPECT_EQ(rd["last"]["output"].get<double>(), last.output());
  EXPECT_GT(read["topics"]["updraft/live/flight_states"]["count"].get<int>(), 100);

  // WHEN it is played at twice its speed to `updraft echo` on another domain
  auto& echo = start({kBin + "/updraft", "echo", "detections", "--domain", "223", "--count",
                      std::to_string(detections.size())});
  const auto t0 = std::chrono::steady_clock::now();
  std::string out, err;
  ASSERT_EQ(run_command({kBin + "/updraft", "play", file, "--domain", "223", "--topics", "detections", "--speed", "2",
                         "--wait-readers", "1"},
                        &out, &err, 240s),
            0)
      << err;
  const double played_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(echo.wait(60s), 0) << echo.stderr_text();
  // THEN echo receives every recorded detection, the same, in order ...
  std::istringstream lines(echo.stdout_text());
  std::string line;
  std::size_t i = 0;
  for (; std::getline(lines, line) && i < detections.size(); ++i) {
    updraft::msg::ThermalDetection d;
    ASSERT_TRUE(updraft::dds::decode_cdr(detections[i].data, d));
    const json j = json::parse(line);
    EXPECT_EQ(j["aircraft_id"], d.aircraft_id()) << i;
    EXPECT_EQ(j["time_us"].get<std::uint64_t>(), d.time_us()) << i;
    EXPECT_EQ(j["verdict"].get<int>(), d.verdict()) << i;
    EXPECT_EQ(j["output"].get<double>(), d.output()) << i;
    EXPECT_EQ(j["model_id"], d.model_id()) << i;
  }
  EXPECT_EQ(i, detections.size());
  // ... with the recording's timing: at twice its speed it cannot take less than half its span
  const double span_s = 1e-9 * static_cast<double>(detections.back().log_time_ns - detections.front().log_time_ns);
  EXPECT_GE(played_s, span_s / 2 - 0.05) << "span " << span_s << " s";
  EXPECT_THAT(err, HasSubstr(fmt::format("played {} messages of 1 topic(s)", detections.size())));
}

TEST_F(FoxgloveAndMcap, AKilledRecordingIsReadUpToItsLastChunkAndADamagedOnePlaysWhatIsValid) {
  const std::string file = dir_.path() + "/killed.mcap";
  // GIVEN a recorder writing a chunk every 0.3 s, killed with SIGKILL mid-flight
  auto& recorder = start({kBin + "/updraft", "record", file, "--domain", "224", "--chunk-s", "0.3", "--topics",
                          "detections,live_flight_states"});
  ASSERT_TRUE(wait_recording<updraft::msg::LiveFlightState>(224)) << recorder.stderr_text();  // --topics order
  // (the EKF: its detections come at once, where the default learned detector is trained
  // first, which instrumented takes longer than the test waits)
  start(live(224, dir_.path() + "/live", {"--method", "ekf"}));
  // (some chunks' worth of flight, detections among them: the file grows chunk by chunk,
  // and our reader reads a file still being written up to its last whole chunk)
  const auto recorded = [&] {
    return fs::exists(file) && fs::file_size(file) >= 30000 && !messages_of(file, "updraft/detections").empty();
  };
  for (int i = 0; i < 2400 && !recorded(); ++i) std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(recorded()) << recorder.stderr_text();
  recorder.signal(SIGKILL);
  recorder.wait(10s);
  // WHEN MCAP's streaming reader and ours read it
  const json streamed = node({"read_mcap.js", file, "--stream"});
  updraft::mcap::Scan scan;
  const auto detections = messages_of(file, "updraft/detections", &scan);
  // THEN both find the same messages, those of every chunk written before the kill, and
  // ours says where the file ends
  EXPECT_FALSE(streamed["done"].get<bool>());
  ASSERT_GT(detections.size(), 0u);
  EXPECT_EQ(streamed["topics"]["updraft/detections"]["count"].get<std::size_t>(), detections.size());
  EXPECT_THAT(scan.error, HasSubstr("truncated"));
  EXPECT_THAT(scan.error, HasSubstr(file + ": at byte "));
  // AND `updraft play` plays them all and exits with one error that names the offset
  std::string out, err;
  EXPECT_EQ(run_command({kBin + "/updraft", "play", file, "--domain", "225", "--speed", "0"}, &out, &err, 120s), 1);
  EXPECT_THAT(err, HasSubstr(fmt::format("played {} messages", scan.messages)));
  EXPECT_THAT(err, HasSubstr(scan.error));

  // GIVEN the same file with one byte of its second chunk flipped
  std::string bytes = read_file(file);
  std::vector<std::size_t> chunks;
  for (std::size_t at = 8; at + 9 <= bytes.size();) {
    std::uint64_t length = 0;
    for (int k = 7; k >= 0; --k) length = (length << 8) | static_cast<unsigned char>(bytes[at + 1 + k]);
    if (at + 9 + length > bytes.size()) break;  // the record the kill cut short
    if (bytes[at] == '\x06') chunks.push_back(at);
    at += 9 + length;
  }
  ASSERT_GE(chunks.size(), 2u);
  bytes[chunks[1] + 80] = static_cast<char>(bytes[chunks[1] + 80] ^ 0x40);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
  updraft::mcap::Scan damaged;
  messages_of(file, "updraft/detections", &damaged);
  // THEN play plays the first chunk's messages, and names the second chunk's offset
  ASSERT_GT(damaged.messages, 0u);
  ASSERT_LT(damaged.messages, scan.messages);
  EXPECT_EQ(run_command({kBin + "/updraft", "play", file, "--domain", "225", "--speed", "0"}, &out, &err, 120s), 1);
  EXPECT_THAT(err, HasSubstr(fmt::format("played {} messages", damaged.messages)));
  EXPECT_THAT(err, HasSubstr(file + ": at byte " + std::to_string(chunks[1])));
}

}  // namespace

namespace {

TEST_F(FoxgloveAndMcap, AReplayedIgcFlightIsWrittenAsMcapWithItsFixesOnTheMap) {
  // GIVEN the real flight replayed as fast as possible into an MCAP file
  const std::string file = dir_.path() + "/olsztyn.mcap";
  std::string out, err;
  ASSERT_EQ(run_command({kBin + "/updraft", "replay", UPDRAFT_SOURCE_DIR "/deploy/flights/olsztyn.igc", "--speed", "0",
                         "--domain", "225", "--mcap", file},
                        &out, &err, 120s),
            0)
      << err;
  // WHEN MCAP's own reader reads it
  const json read = node({"read_mcap.js", file});
  // THEN it has every replayed flight state and as many fixes, stamped with the log's times,
  // and x = y = 0 is the log's first fix (B1016435346296N02025184E: 53 deg 46.296', 20 deg
  // 25.184'), where the glider still stood when the first state was replayed
  const std::smatch m = [&] {
    std::smatch r;
    std::regex_search(err, r, std::regex("replayed ([0-9]+) of"));
    return r;
  }();
  ASSERT_EQ(m.size(), 2u) << err;
  const auto states = std::stoul(m[1]);
  EXPECT_GT(states, 1000u);
  const auto& t = read["topics"];
  EXPECT_EQ(t["updraft/live/flight_states"]["count"].get<std::size_t>(), states);
  EXPECT_EQ(t["/updraft/location"]["count"].get<std::size_t>(), states);
  EXPECT_EQ(t["/updraft/location"]["schema"], "foxglove.LocationFix");
  const auto& first = t["/updraft/location"]["first"];
  EXPECT_NEAR(first["latitude"].get<double>(), 53.0 + 46.296 / 60.0, 1e-9);
  EXPECT_NEAR(first["longitude"].get<double>(), 20.0 + 25.184 / 60.0, 1e-9);
  const auto& state = t["updraft/live/flight_states"]["first"];
  EXPECT_EQ(first["frame_id"], state["aircraft_id"]);
  EXPECT_EQ(state["x_m"].get<double>(), 0.0);
  EXPECT_EQ(state["y_m"].get<double>(), 0.0);
  // stamped 2011-09-02 (HFDTE020911), as the state
  EXPECT_EQ(first["timestamp"]["sec"].get<std::uint64_t>(), state["time_us"].get<std::uint64_t>() / 1000000);
  EXPECT_GT(first["timestamp"]["sec"].get<std::uint64_t>(), 1314921600u);
  EXPECT_LT(first["timestamp"]["sec"].get<std::uint64_t>(), 1314921600u + 86400u);
  EXPECT_EQ(t["updraft/live/flight_states"]["last_log_time_ns"].get<std::uint64_t>() / 1000,
            t["updraft/live/flight_states"]["last"]["time_us"].get<std::uint64_t>());
}

}  // namespace

namespace {

updraft::msg::ThermalDetection numbered_detection(std::uint64_t i) {
  updraft::msg::ThermalDetection d;
  d.aircraft_id("BE-" + std::to_string(i % 3));
  d.time_us(100000 * i);
  d.measured_time_us(100000 * i - 50000);
  d.verdict(static_cast<std::uint8_t>(i % 3));
  d.output(-0.5 + 0.001 * static_cast<double>(i % 1000));
  d.confidence(0.5);
  d.model_id("a big-endian writer");
  return d;
}

TEST_F(FoxgloveAndMcap, ABigEndianWritersSamplesReachFoxgloveAndTheRecordingAsTheyWereSent) {
  // GIVEN a bridge and a recorder, and a writer that sends its detections big-endian (as a
  // big-endian host or another vendor may: bytes this library's own writers never produce)
  const std::string file = dir_.path() + "/big-endian.mcap";
  auto& bridge = start({kBin + "/updraft", "bridge", "--foxglove", "0", "--domain", "226", "--topics", "detections"});
  auto& recorder = start({kBin + "/updraft", "record", file, "--domain", "226", "--topics", "detections"});
  const std::string url = url_of(bridge);
  updraft::dds::Participant participant(226, updraft::dds::resolve_profiles_file(""), "big-endian-writer");
  updraft::dds::Writer<updraft::msg::ThermalDetection> writer(participant);
  ASSERT_TRUE(writer.wait_for_readers(2, 60s)) << bridge.stderr_text() << recorder.stderr_text();
  // WHEN it writes one every 20 ms while Foxglove's own client subscribes (the bridge
  // advertises the topic at its first sample) and takes 2 s of them
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> written{0};
  std::thread writing([&] {
    for (std::uint64_t i = 1; !stop && i < 20000; ++i) {
      const auto d = numbered_detection(i);
      const std::string bytes = updraft::test::big_endian_cdr(d);
      {
        updraft::dds::GivenPayload given(bytes);
        if (!writer.write(d)) break;
      }
      written = i;
      std::this_thread::sleep_for(20ms);
    }
  });
  const json seen = node({"foxglove_client.js", url, "2", "updraft/detections"});
  stop = true;
  writing.join();
  ASSERT_TRUE(writer.wait_for_acknowledgments(10s));
  recorder.signal(SIGINT);
  ASSERT_EQ(recorder.wait(30s), 0) << recorder.stderr_text();
  // THEN the client's first and last messages are the bytes written for them, big-endian
  const auto& t = seen["topics"]["updraft/detections"];
  ASSERT_GT(t["count"].get<int>(), 10) << seen.dump();
  for (const char* which : {"first", "last"}) {
    const std::uint64_t i = t[which]["time_us"].get<std::uint64_t>() / 100000;
    EXPECT_EQ(t[std::string(which) + "_hex"], updraft::test::hex(updraft::test::big_endian_cdr(numbered_detection(i))))
        << which << " (detection " << i << ")";
    EXPECT_EQ(t[which]["model_id"], "a big-endian writer");
  }
  // AND the recording holds every one written, each as its bytes were sent
  const auto recorded = messages_of(file, "updraft/detections");
  ASSERT_EQ(recorded.size(), written.load());
  for (std::size_t k = 0; k < recorded.size(); ++k) {
    ASSERT_EQ(updraft::test::hex(recorded[k].data), updraft::test::hex(updraft::test::big_endian_cdr(numbered_detection(k + 1))))
        << "message " << k;
  }
}

}  // namespace
