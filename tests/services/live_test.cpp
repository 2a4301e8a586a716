// `updraft live` end to end with real processes: gliders fly through the quick preset's
// known thermal, the detector (trained on the spot) calls it, the score says so.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <sstream>
#include <thread>

#include "support/subprocess.h"

using namespace std::chrono_literals;
using updraft::test::run_command;
using updraft::test::read_file;
using updraft::test::TempDir;
namespace fs = std::filesystem;

namespace {

/// The quick preset with a live flight of `seconds`, written into `dir`; returns its path.
std::string quick_flight_of(const std::string& dir, int seconds) {
  std::string text = read_file(UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto");
  text.replace(text.find("duration_s: 200"), 15, "duration_s: " + std::to_string(seconds));
  text.replace(text.find("../aircraft/"), 12, UPDRAFT_SOURCE_DIR "/deploy/aircraft/");
  const std::string path = dir + "/quick-" + std::to_string(seconds) + "s.textproto";
  std::ofstream(path) << text;
  return path;
}

}  // namespace

TEST(Live, TwoGlidersFindTheKnownThermal) {
  TempDir tmp;
  const std::string out = tmp.path() + "/live";
  // The quick preset flown at 10 x real time (200 s of flight in about 20 s, 10 ms per
  // step): the pacing is under test. The subscriber sees every detection because the flight
  // waits for it (--wait-subscribers), not because of the rate.
  std::string text = read_file(UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto");
  text.replace(text.find("real_time_factor: 0"), 19, "real_time_factor: 10");
  text.replace(text.find("../aircraft/"), 12, UPDRAFT_SOURCE_DIR "/deploy/aircraft/");
  const std::string experiment = tmp.path() + "/quick-rt10.textproto";
  std::ofstream(experiment) << text;
  // A subscriber process that knows only detections.idl, under ROS 2 names.
  updraft::test::Subprocess subscriber({UPDRAFT_BIN_DIR "/detections_subscriber", "178", "--ros"});
  const auto t0 = std::chrono::steady_clock::now();
  updraft::test::Subprocess live({UPDRAFT_BIN_DIR "/updraft", "live", experiment, "--gliders", "2", "--out", out,
                                  "--domain", "178", "--ros-naming", "--method", "neuron", "--wait-subscribers", "1"});
  // Keep reading the subscriber's output while the flight runs, so that it never blocks.
  int rc = -1;
  while ((rc = live.wait(50ms)) == -1 && std::chrono::steady_clock::now() - t0 < 300s) subscriber.stdout_text();
  const std::string err = live.stderr_text();
  ASSERT_EQ(rc, 0) << err;
  EXPECT_GE(std::chrono::steady_clock::now() - t0, 19s);  // paced by the real-time factor
  subscriber.signal(SIGTERM);
  EXPECT_EQ(subscriber.wait(30s), 0);
  const std::string seen = subscriber.stdout_text();
  // Every detection of both gliders: 2000 steps each, one per full 8-sample window.
  for (const char* id : {"g1 t=", "g2 t="}) {
    std::size_t n = 0;
    for (auto at = seen.find(id); at != std::string::npos; at = seen.find(id, at + 1)) n += at == 0 || seen[at - 1] == '\n';
    EXPECT_EQ(n, 2000u - 8u + 1u) << id;
  }
  EXPECT_THAT(seen, ::testing::ContainsRegex("g1 t=1[0-9][0-9]\\.[0-9]+ s rising"));
  std::ifstream in(out + "/score.json");
  const auto score = nlohmann::json::parse(in);
  ASSERT_TRUE(score["aircraft"].contains("g1")) << score.dump();
  ASSERT_TRUE(score["aircraft"].contains("g2")) << score.dump();
  for (const char* id : {"g1", "g2"}) {
    const auto& a = score["aircraft"][id];
    // 200 s at 0.1 s: 2000 steps, a detection for each full 8-sample window.
    EXPECT_EQ(a["steps"], 2000) << id;
    EXPECT_EQ(a["detections"], 2000 - 8 + 1) << id;
    ASSERT_EQ(a["encounters"].size(), 1u) << id;
    EXPECT_TRUE(a["encounters"][0]["detected"]) << id;
    EXPECT_EQ(a["missed_thermals"], 0) << id;
    // One: its "rising" starts on the thermal's rim, where the true w is still below the
    // label's 0.5 m/s (a false alarm, as every method's is counted).
    EXPECT_EQ(a["false_alarms"], 1) << id;
  }
  EXPECT_TRUE(fs::is_regular_file(out + "/flight_g1.csv"));
  EXPECT_TRUE(fs::is_regular_file(out + "/flight_g1.png"));
  // Every detection's latency, from its newest flight state's source timestamp (stamped by
  // the detector) to its reception here; the services' logs kept with the results.
  EXPECT_EQ(score["latency_s"]["detections"], 2 * (2000 - 8 + 1));
  EXPECT_GT(score["latency_s"]["p50"].get<double>(), 0.0);
  EXPECT_LE(score["latency_s"]["p50"].get<double>(), score["latency_s"]["p99"].get<double>());
  // (How small it is, is scripts/bench-live's to say; here only that each detection came
  // while the flight went on, not after it.)
  EXPECT_LT(score["latency_s"]["max"].get<double>(), 20.0);
  EXPECT_FALSE(fs::exists(out + ".logs"));
  const std::string gliders = read_file(out + "/logs/gliders.log");
  // It says how late its steps ended against the wall clock. Whether it kept real time is a
  // benchmark's question (scripts/bench-live): on a loaded machine it may not, and that is
  // no failure of the flight.
  EXPECT_THAT(gliders, ::testing::ContainsRegex("real time x10: steps ended late by p50 [0-9.]+ ms, p99 [0-9.]+ ms"))
      << gliders;
  EXPECT_THAT(err, ::testing::HasSubstr("training one first"));
}

TEST(Live, AFlightThatWaitsForASubscriberStartsNoGliderWithoutOne) {
  // GIVEN a live flight asked to wait for one subscriber of its detections, and none
  TempDir tmp;
  const std::string out = tmp.path() + "/live";
  updraft::test::Subprocess live({UPDRAFT_BIN_DIR "/updraft", "live", UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto",
                                  "--out", out, "--domain", "179", "--method", "netto", "--no-plots", "--wait-subscribers", "1"});
  // THEN it says it waits (its decision, as it logs it) ...
  ASSERT_TRUE(live.wait_for_stderr(
      [](const std::string& e) { return e.find("waiting for 1 subscriber(s) of updraft/detections") != std::string::npos; }, 120s))
      << live.stderr_text();
  // ... and, stopped while it waits, it has started no glider and scored nothing
  live.signal(SIGINT);
  EXPECT_EQ(live.wait(60s), 130) << live.stderr_text();
  EXPECT_TRUE(fs::exists(out + ".logs/detector.log"));
  EXPECT_FALSE(fs::exists(out + ".logs/gliders.log"));
  EXPECT_FALSE(fs::exists(out + "/score.json"));
}

TEST(Live, TheThermalEkfFliesLiveToo) {
  // GIVEN the quick preset's flight as fast as it goes, the detector running the EKF
  TempDir tmp;
  const std::string out = tmp.path() + "/live";
  std::string err;
  ASSERT_EQ(run_command({UPDRAFT_BIN_DIR "/updraft", "live", UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto",
                         "--gliders", "2", "--out", out, "--domain", "179", "--method", "ekf", "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // THEN the detector ran the EKF, estimated the thermal, and both gliders' encounters
  // with the known thermal were called, with no false alarm in the still air around it
  const std::string detector = read_file(out + "/logs/detector.log");
  EXPECT_THAT(detector, ::testing::HasSubstr("method ekf: ekf(trigger 0.7 m/s")) << detector;
  EXPECT_THAT(detector, ::testing::ContainsRegex("published [0-9]+ detections and [1-9][0-9]* thermal estimates")) << detector;
  const auto score = nlohmann::json::parse(read_file(out + "/score.json"));
  for (const char* id : {"g1", "g2"}) {
    const auto& a = score["aircraft"][id];
    ASSERT_EQ(a["encounters"].size(), 1u) << id << score.dump();
    EXPECT_TRUE(a["encounters"][0]["detected"]) << id;
    EXPECT_EQ(a["missed_thermals"], 0) << id;
    // None: the EKF's "rising" (thermalling) starts once its low-passed netto passes the
    // trigger, inside the core, where the true w is past the label's 0.5 m/s.
    EXPECT_EQ(a["false_alarms"], 0) << id;
  }
}

TEST(Live, TheAtmosphereFreesTheWriterOfEveryFleetThatLeft) {
  // GIVEN a live atmosphere that outlives the fleets it serves (a 5 s flight each)
  TempDir tmp;
  const std::string experiment = quick_flight_of(tmp.path(), 5);
  const std::string domain = "177";
  updraft::test::Subprocess atmosphere({UPDRAFT_BIN_DIR "/updraft-atmosphere", experiment, "--live", "--domain", domain});
  // (A reader of the flight states, so that a fleet does not wait for one before it flies.)
  updraft::test::Subprocess states({UPDRAFT_BIN_DIR "/updraft", "echo", "live_flight_states", "--domain", domain});
  // WHEN two fleets fly one after the other, and each has left
  int freed = 0;
  for (const char* name : {"fleet-a", "fleet-b"}) {
    std::string err;
    ASSERT_EQ(run_command({UPDRAFT_BIN_DIR "/updraft-glider", experiment, "--live", "--fleet", "2", "--name", name,
                           "--alpha-deg", "1", "--domain", domain},
                          nullptr, &err),
              0)
        << err;
    // THEN the atmosphere frees the writer of that fleet's partition once its reader is gone
    ++freed;
    ASSERT_TRUE(atmosphere.wait_for_stderr(
        [&](const std::string& e) {
          std::size_t n = 0;
          for (auto at = e.find("whose reader left; 0 kept"); at != std::string::npos; at = e.find("whose reader left; 0 kept", at + 1)) ++n;
          return n >= static_cast<std::size_t>(freed);
        },
        30s))
        << atmosphere.stderr_text();
  }
  atmosphere.signal(SIGTERM);
  ASSERT_EQ(atmosphere.wait(30s), 0) << atmosphere.stderr_text();
  EXPECT_THAT(atmosphere.stderr_text(), ::testing::HasSubstr("0 fleet writer(s) kept, 2 freed after their fleet left"));
}

TEST(Live, AGliderWhoseParticipantIsRenewedMidFlightGoesOnFromTheStepItHadReached) {
  // GIVEN a 40-s live flight (400 steps) whose processes discover each other through a
  // Discovery Server on loopback (BACKUP, its files in the test's folder), and a reader of its
  // flight states
  TempDir tmp;
  const std::string experiment = quick_flight_of(tmp.path(), 40);
  const std::string domain = "176";
  updraft::test::Subprocess server({"/bin/sh", "-c",
                                    "cd " + tmp.path() + " && exec fast-discovery-server -i 0 -l 127.0.0.1 -p 11976 -b -x " +
                                        UPDRAFT_SOURCE_DIR "/deploy/dds/discovery_server.xml"});
  ASSERT_TRUE(server.wait_for_stdout([](const std::string& o) { return o.find("Server is running") != std::string::npos; }, 30s))
      << server.stdout_text() << server.stderr_text();
  const std::map<std::string, std::string> client{{"ROS_DISCOVERY_SERVER", "127.0.0.1:11976"}};
  updraft::test::Subprocess atmosphere({UPDRAFT_BIN_DIR "/updraft-atmosphere", experiment, "--live", "--domain", domain}, client);
  const auto count_lines = [](const std::string& s) { return std::count(s.begin(), s.end(), '\n'); };
  // Flies once and returns every flight state the reader printed (with its writer and
  // sequence number there), and the glider's log.
  const auto fly = [&](bool stopped_midway, std::string* log) {
    updraft::test::Subprocess states(
        {UPDRAFT_BIN_DIR "/updraft", "echo", "live_flight_states", "--domain", domain, "--count", "400", "--writer"}, client);
    // (Its freeze is not what renews it here: that path has its test in sweep_dds_test.cpp.)
    auto glider_env = client;
    glider_env["UPDRAFT_FROZEN_BOUND_S"] = "600";
    updraft::test::Subprocess glider({UPDRAFT_BIN_DIR "/updraft-glider", experiment, "--live", "--alpha-deg", "1", "--domain",
                                      domain, "--real-time-factor", stopped_midway ? "4" : "0"},
                                     glider_env);
    if (stopped_midway) {
      // WHEN, a quarter of the way, the glider is stopped past the server's lease (20 s, Fast
      // DDS's default: the fault itself). Woken, it has lost the server, and flies on only once
      // it has made a new participant (dds::with_participant_renewal).
      EXPECT_TRUE(states.wait_for_stdout([&](const std::string& o) { return count_lines(o) >= 100; }, 60s))
          << glider.stderr_text();
      glider.signal(SIGSTOP);
      std::this_thread::sleep_for(21s);
      glider.signal(SIGCONT);
    }
    EXPECT_EQ(glider.wait(120s), 0) << glider.stderr_text();
    EXPECT_EQ(states.wait(30s), 0) << states.stderr_text();
    *log = glider.stderr_text();
    std::vector<nlohmann::json> lines;
    std::istringstream in(states.stdout_text());
    for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
    return lines;
  };
  // Each writer's samples, numbered 1, 2, ... with none missing: how many writers there were.
  const auto writers_without_gaps = [](const std::vector<nlohmann::json>& lines) {
    std::map<std::string, std::int64_t> last;
    for (const auto& l : lines) {
      auto& n = last[l.at("writer").get<std::string>()];
      EXPECT_EQ(l.at("sequence").get<std::int64_t>(), n + 1) << l.dump();
      n = l.at("sequence").get<std::int64_t>();
    }
    return last.size();
  };
  std::string reference_log;
  const auto reference = fly(false, &reference_log);
  ASSERT_EQ(reference.size(), 400u) << reference_log;
  EXPECT_EQ(writers_without_gaps(reference), 1u);
  std::string log;
  const auto renewed = fly(true, &log);
  // THEN it made a new participant and went on from where it was: every step's flight state
  // once, in order, with the same sensor noise, as in the flight nobody stopped
  // (the server lost, a new participant looked for one, and took over once it found it)
  EXPECT_THAT(log, ::testing::HasSubstr("the new participant has found a Discovery Server: starting again with it")) << log;
  EXPECT_THAT(log, ::testing::Not(::testing::HasSubstr("was frozen for"))) << log;
  EXPECT_THAT(log, ::testing::ContainsRegex("going on from step [0-9]+ \\([0-9.]+ s flown\\)")) << log;
  ASSERT_EQ(renewed.size(), reference.size()) << log;
  for (std::size_t i = 0; i < reference.size(); ++i)
    ASSERT_EQ(renewed[i].at("sample"), reference[i].at("sample")) << "flight state " << i;
  // ... from the old participant's writer, then the new one's, neither losing one on the way
  EXPECT_EQ(writers_without_gaps(renewed), 2u);
  atmosphere.signal(SIGTERM);
  EXPECT_EQ(atmosphere.wait(30s), 0) << atmosphere.stderr_text();
  server.signal(SIGTERM);
  server.wait(10s);
}
