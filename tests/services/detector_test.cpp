// updraft-detector as a real process: flight states go in over DDS, detections come out,
// read by a subscriber that uses only the published IDL (detections.idl) and bare Fast DDS.
#include "experiment/config.h"
#include "learning/classifier.h"
#include "physics/sensors.h"
#include "util/units.h"
#include "support/paths.h"
#include "support/subprocess.h"

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <signal.h>
#include <cmath>
#include <limits>
#include <set>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include "detections.h"
#include "detectionsPubSubTypes.h"
#include "updraft.h"
#include "updraftPubSubTypes.h"

using namespace std::chrono_literals;
using ::testing::HasSubstr;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::TempDir;

// The generated type-object registration (updraftTypeObject.h, detectionsTypeObject.h),
// declared here rather than included: those headers put a using-directive for Fast DDS's
// types namespace at global scope, whose operator== templates make Eigen's and Protobuf's
// comparisons ambiguous in this file.
void registerupdraftTypes();
void registerdetectionsTypes();

namespace {

// Only inside this namespace: Fast DDS's operators make Eigen's and Protobuf's ambiguous.
using namespace eprosima::fastdds::dds;

using updraft::test::kBin;
using updraft::test::kQuick;
constexpr int kDomain = 170;

/// Bare Fast DDS endpoints on the detector's topics, as another team's program would have.
class ForeignPeer {
 public:
  explicit ForeignPeer(int domain = kDomain) {
    registerupdraftTypes();
    registerdetectionsTypes();
    p_ = DomainParticipantFactory::get_instance()->create_participant(domain, PARTICIPANT_QOS_DEFAULT);
    TypeSupport in(new updraft::msg::LiveFlightStatePubSubType());
    TypeSupport out(new updraft::msg::ThermalDetectionPubSubType());
    in.register_type(p_);
    out.register_type(p_);
    DataWriterQos wq = DATAWRITER_QOS_DEFAULT;
    wq.history().kind = KEEP_ALL_HISTORY_QOS;
    writer_ = p_->create_publisher(PUBLISHER_QOS_DEFAULT)
                  ->create_datawriter(p_->create_topic("updraft/live/flight_states", in.get_type_name(), TOPIC_QOS_DEFAULT), wq);
    DataReaderQos rq = DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    rq.history().kind = KEEP_ALL_HISTORY_QOS;
    // Also what the detector wrote before its writer learnt of this reader: discovery is not
    // symmetric, and this reader matching first says nothing of the writer's side.
    rq.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
    reader_ = p_->create_subscriber(SUBSCRIBER_QOS_DEFAULT)
                  ->create_datareader(p_->create_topic("updraft/detections", out.get_type_name(), TOPIC_QOS_DEFAULT), rq);
  }
  ~ForeignPeer() {
    p_->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(p_);
  }

  bool wait_matched(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      PublicationMatchedStatus pm;
      SubscriptionMatchedStatus sm;
      writer_->get_publication_matched_status(pm);
      reader_->get_subscription_matched_status(sm);
      if (pm.current_count > 0 && sm.current_count > 0) return true;
      reader_->wait_for_unread_message({0, 20'000'000});  // a bounded wait on the reader
    }
    return false;
  }

  bool wait_writer_matched(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      PublicationMatchedStatus pm;
      writer_->get_publication_matched_status(pm);
      if (pm.current_count > 0) return true;
      reader_->wait_for_unread_message({0, 20'000'000});
    }
    return false;
  }

  bool write(const updraft::msg::LiveFlightState& s) { return writer_->write(const_cast<updraft::msg::LiveFlightState*>(&s)); }

  /// Takes detections until `count` have arrived or the timeout passes.
  std::vector<updraft::msg::ThermalDetection> take(std::size_t count, std::chrono::milliseconds timeout) {
    std::vector<updraft::msg::ThermalDetection> got;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (got.size() < count && std::chrono::steady_clock::now() < deadline) {
      if (!reader_->wait_for_unread_message({0, 100'000'000})) continue;
      updraft::msg::ThermalDetection d;
      SampleInfo info;
      while (reader_->take_next_sample(&d, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) got.push_back(d);
      }
    }
    return got;
  }

 private:
  DomainParticipant* p_ = nullptr;
  DataWriter* writer_ = nullptr;
  DataReader* reader_ = nullptr;
};

constexpr int kSteps = 40;

/// What a glider of the quick preset at `alpha_rad` measures in air rising at `w_m_s`, as
/// aircraft `id` at step `k` (10 Hz).
updraft::msg::LiveFlightState state_at(double alpha_rad, const std::string& id, int k, double w_m_s) {
  static const auto spec = updraft::experiment::load_experiment(kQuick);
  static const updraft::physics::SensorModel sensors(spec.aircraft, {});  // no noise: the rng draws nothing
  updraft::Rng rng(1);
  const auto m = sensors.measure(updraft::physics::steady_glide(spec.aircraft, alpha_rad, {w_m_s, 0.0}, 0.0), rng);
  updraft::msg::LiveFlightState s;
  s.aircraft_id(id);
  s.time_us(static_cast<std::uint64_t>(k) * 100'000);
  s.airspeed_m_s(m.airspeed_m_s);
  s.horizontal_airspeed_m_s(m.horizontal_airspeed_m_s);
  s.ground_speed_m_s(m.ground_speed_m_s);
  s.vertical_speed_m_s(m.vertical_speed_m_s);
  s.alpha_rad(m.alpha_rad);
  s.lift_to_drag(m.lift_to_drag);
  s.glide_angle_rad(m.glide_angle_rad);
  s.flight_path_angle_rad(m.flight_path_angle_rad);
  return s;
}

/// The same at the model's angle of attack.
updraft::msg::LiveFlightState state_of(const updraft::learning::Model& model, const std::string& id, int k, double w_m_s) {
  return state_at(updraft::deg_to_rad(model.provenance.alpha_deg), id, k, w_m_s);
}

void feed(ForeignPeer& peer, const updraft::learning::Model& model) {
  for (int k = 0; k < kSteps; ++k) ASSERT_TRUE(peer.write(state_of(model, "g1", k, k < 20 ? -2.0 : 2.0)));
  updraft::msg::LiveFlightState bad;
  bad.aircraft_id("bad");
  bad.vertical_speed_m_s(std::numeric_limits<double>::quiet_NaN());
  ASSERT_TRUE(peer.write(bad));
}

std::string train_quick_model(const TempDir& tmp) {
  std::string err;
  EXPECT_EQ(run_command({kBin + "/updraft", "sweep", "--in-process", kQuick, "--out", tmp.path() + "/q", "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  return tmp.path() + "/q/model.pb";
}

}  // namespace

TEST(Detector, FlightStatesInDetectionsOut) {
  // GIVEN a model trained by the quick sweep and a detector running it
  TempDir tmp;
  const std::string model_path = train_quick_model(tmp);
  const auto model = updraft::learning::load_checkpoint(model_path);
  Subprocess detector({kBin + "/updraft-detector", kQuick, "--method", "neuron", "--model", model_path, "--domain", std::to_string(kDomain)});
  ForeignPeer peer;
  ASSERT_TRUE(peer.wait_matched(30s)) << detector.stderr_text();

  // WHEN a glider at the model's angle of attack flies 2 s of sink then 2 s of lift (10 Hz),
  // and a foreign writer sends a garbage state
  // (Two more readers of the detections, started together with the feed: both read
  // TRANSIENT_LOCAL, so what was written before they matched reaches them too.)
  Subprocess subscriber({kBin + "/detections_subscriber", std::to_string(kDomain), "--count", "33"});
  Subprocess echo({kBin + "/updraft", "echo", "detections", "--domain", std::to_string(kDomain), "--count", "33"});
  feed(peer, model);
  // THEN one detection per step once the window is full, sink then lift, nothing for garbage
  const std::size_t window = model.classifier.spec.window;
  const auto got = peer.take(kSteps - window + 1, 30s);
  ASSERT_EQ(got.size(), kSteps - window + 1) << detector.stderr_text();
  for (const auto& d : got) {
    EXPECT_EQ(d.aircraft_id(), "g1");
    EXPECT_EQ(d.model_id(), model.model_id);
    EXPECT_EQ(d.measured_time_us(), d.time_us());
    EXPECT_DOUBLE_EQ(d.confidence(), std::abs(d.output()));
    const double t_s = static_cast<double>(d.time_us()) / 1e6;
    if (t_s < 1.95) {
      EXPECT_EQ(d.verdict(), updraft::msg::VERDICT_SINKING) << t_s << " " << d.output();
    }
    // A window wholly in the lift (its oldest sample at 2.0 s or later).
    if (t_s >= 2.0 + 0.1 * static_cast<double>(window - 1) - 1e-9) {
      EXPECT_EQ(d.verdict(), updraft::msg::VERDICT_RISING) << t_s << " " << d.output();
    }
  }
  // The stand-alone subscriber (the README's example) got every detection too (before the
  // detector stops: one that matched late reads them from its writer's history).
  const int subscriber_rc = subscriber.wait(30s);
  const std::string lines = subscriber.stdout_text();
  ASSERT_EQ(subscriber_rc, 0) << std::count(lines.begin(), lines.end(), '\n') << " lines:\n" << lines
                              << subscriber.stderr_text();
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 33);
  EXPECT_THAT(lines, HasSubstr("g1 t=0.700 s sinking"));
  EXPECT_THAT(lines, HasSubstr("g1 t=3.900 s rising"));
  // `updraft echo detections` printed them as JSON lines.
  const int echo_rc = echo.wait(60s);
  const std::string json = echo.stdout_text();
  ASSERT_EQ(echo_rc, 0) << std::count(json.begin(), json.end(), '\n') << " lines:\n" << json << echo.stderr_text();
  EXPECT_EQ(std::count(json.begin(), json.end(), '\n'), 33);
  detector.signal(SIGTERM);
  ASSERT_EQ(detector.wait(30s), 0);
  EXPECT_THAT(detector.stderr_text(), HasSubstr("dropped a flight state from writer"));
  EXPECT_THAT(detector.stderr_text(), HasSubstr("published 33 detections and 0 thermal estimates; dropped 1 flight states"));
  EXPECT_THAT(json, HasSubstr("\"aircraft_id\":\"g1\""));
  EXPECT_THAT(json, HasSubstr("\"time_us\":3900000"));
  EXPECT_THAT(json, HasSubstr("\"verdict\":2"));  // VERDICT_RISING, printed from the type
  EXPECT_THAT(json, HasSubstr("\"model_id\":\"" + model.model_id + "\""));
}

TEST(Detector, ALearnedDetectorCallsTheLiftLive) {
  // GIVEN the learned detector trained by the shipped detector-training experiment
  TempDir tmp;
  std::string err;
  ASSERT_EQ(run_command({kBin + "/updraft", "sweep", "--in-process", UPDRAFT_SOURCE_DIR "/deploy/experiments/learned.textproto",
                         "--out", tmp.path() + "/l", "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  const std::string model_path = tmp.path() + "/l/model.pb";
  const auto model = updraft::learning::load_checkpoint(model_path);
  ASSERT_TRUE(model.detector);
  // ... refused with the paper's network in its place, and the paper's network refused
  // without its model, in one line each
  EXPECT_EQ(run_command({kBin + "/updraft-detector", kQuick, "--method", "neuron", "--domain", std::to_string(kDomain + 2)},
                        nullptr, &err),
            2);
  EXPECT_THAT(err, HasSubstr("--method neuron needs --model"));
  const std::string quick_model = train_quick_model(tmp);
  EXPECT_NE(run_command({kBin + "/updraft-detector", kQuick, "--method", "learned", "--model", quick_model, "--domain",
                         std::to_string(kDomain + 2)},
                        nullptr, &err),
            0);
  EXPECT_THAT(err, HasSubstr("the learned detector needs a learned detector's checkpoint"));
  Subprocess detector({kBin + "/updraft-detector", kQuick, "--method", "learned", "--model", model_path, "--domain",
                       std::to_string(kDomain + 2)});
  ForeignPeer peer(kDomain + 2);
  ASSERT_TRUE(peer.wait_matched(30s)) << detector.stderr_text();
  // WHEN the UAV glides straight 20 s through sinking air (-1 m/s), then 20 s through a 2.5 m/s
  // thermal (10 Hz), its position and height as it flies
  const int steps = 400;
  double x_m = 0.0, z_m = 300.0;  // straight along x, climbing or sinking with the air
  for (int k = 0; k < steps; ++k) {
    auto s = state_at(updraft::deg_to_rad(3.0), "g1", k, k < 200 ? -1.0 : 2.5);
    x_m += 0.1 * s.ground_speed_m_s();
    z_m += 0.1 * s.vertical_speed_m_s();
    s.x_m(x_m);
    s.z_m(z_m);
    ASSERT_TRUE(peer.write(s));
  }
  // THEN, once it has 4 s of past, every state gets a detection under the model's id, up to
  // the last one's: never rising in the sink, and rising within 5 s of entering the lift
  std::vector<updraft::msg::ThermalDetection> got;
  const std::uint64_t last_us = static_cast<std::uint64_t>(steps - 1) * 100'000;
  for (const auto deadline = std::chrono::steady_clock::now() + 60s;
       (got.empty() || got.back().time_us() < last_us) && std::chrono::steady_clock::now() < deadline;) {
    const auto more = peer.take(steps, 500ms);
    got.insert(got.end(), more.begin(), more.end());
  }
  ASSERT_FALSE(got.empty()) << detector.stderr_text();
  ASSERT_EQ(got.back().time_us(), last_us) << detector.stderr_text();
  EXPECT_GE(got.front().time_us(), 4'000'000u);
  EXPECT_LE(got.front().time_us(), 4'300'000u);
  EXPECT_EQ(got.size(), (last_us - got.front().time_us()) / 100'000 + 1) << "one detection per state, none lost";
  double first_rising_s = -1.0;
  for (const auto& d : got) {
    EXPECT_THAT(d.model_id(), HasSubstr(model.model_id));
    const double t_s = static_cast<double>(d.time_us()) / 1e6;
    const bool rising = d.verdict() == updraft::msg::VERDICT_RISING;
    if (t_s < 20.0) {
      EXPECT_FALSE(rising) << t_s << " " << d.output();
    }
    if (rising && first_rising_s < 0) first_rising_s = t_s;
    // (It is sure for 10 s; straight lift much longer than that is rare in what it learned
    // from, where the aircraft circles a thermal once it is in one, and its output then falls.)
    if (first_rising_s > 0 && t_s < first_rising_s + 10.0) {
      EXPECT_TRUE(rising) << t_s << " " << d.output();
    }
  }
  EXPECT_GE(first_rising_s, 20.0);
  EXPECT_LT(first_rising_s, 25.0);
  EXPECT_THAT(detector.stderr_text(), HasSubstr("a learned mlp detector, rising above"));
  detector.signal(SIGTERM);
  ASSERT_EQ(detector.wait(30s), 0);
}

TEST(Echo, UnknownTopicIsOneErrorLine) {
  std::string err;
  EXPECT_EQ(run_command({kBin + "/updraft", "echo", "nonsense", "--domain", std::to_string(kDomain)}, nullptr, &err), 2);
  EXPECT_THAT(err, HasSubstr("echo: unknown topic 'nonsense'; known: air_samples, detections, flight_states"));
}

TEST(Detector, RosNamingFollowsTheConvention) {
  TempDir tmp;
  const std::string model_path = train_quick_model(tmp);
  const auto model = updraft::learning::load_checkpoint(model_path);
  Subprocess detector({kBin + "/updraft-detector", kQuick, "--method", "neuron", "--model", model_path, "--domain",
                       std::to_string(kDomain), "--ros-naming"});
  Subprocess ros_subscriber({kBin + "/detections_subscriber", std::to_string(kDomain), "--ros", "--count", "33"});
  ForeignPeer peer;
  ASSERT_TRUE(peer.wait_writer_matched(30s));
  feed(peer, model);
  ASSERT_EQ(ros_subscriber.wait(60s), 0) << detector.stderr_text();
  EXPECT_THAT(ros_subscriber.stdout_text(), HasSubstr("g1 t=3.900 s rising"));
  EXPECT_THAT(detector.stderr_text(),
              HasSubstr("ROS 2 naming: detections on topic rt/updraft/detections as type updraft::msg::dds_::ThermalDetection_"));
  // Under ROS names the plain topic has no writer: the peer's plain reader matched nothing.
  EXPECT_TRUE(peer.take(1, 500ms).empty());
  detector.signal(SIGTERM);
  EXPECT_EQ(detector.wait(30s), 0);
}

/// The aircraft whose detections a detector keeping at most `max_aircraft` published when
/// aircraft a flies one state short of the model's window, b and c one state each, a the
/// state that fills its window, and then z a whole window (z's detection says all before it
/// was handled: one writer, in order).
/// Its last line must say how many it tracked at the end and pushed out.
std::set<std::string> detected_after_crowding(const std::string& model_path, const updraft::learning::Model& model,
                                              int domain, int max_aircraft, int tracked, int pushed_out) {
  Subprocess detector({kBin + "/updraft-detector", kQuick, "--method", "neuron", "--model", model_path, "--domain",
                       std::to_string(domain), "--max-aircraft", std::to_string(max_aircraft)});
  ForeignPeer peer(domain);
  EXPECT_TRUE(peer.wait_matched(30s)) << detector.stderr_text();
  const int window = static_cast<int>(model.classifier.spec.window);
  for (int k = 0; k + 1 < window; ++k) EXPECT_TRUE(peer.write(state_of(model, "a", k, 2.0)));
  EXPECT_TRUE(peer.write(state_of(model, "b", 0, 2.0)));
  EXPECT_TRUE(peer.write(state_of(model, "c", 0, 2.0)));
  EXPECT_TRUE(peer.write(state_of(model, "a", window - 1, 2.0)));
  for (int k = 0; k < window; ++k) EXPECT_TRUE(peer.write(state_of(model, "z", k, 2.0)));
  std::set<std::string> ids;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (ids.count("z") == 0 && std::chrono::steady_clock::now() < deadline) {
    for (const auto& d : peer.take(1, 1s)) ids.insert(d.aircraft_id());
  }
  EXPECT_EQ(ids.count("z"), 1u) << detector.stderr_text();
  detector.signal(SIGTERM);
  EXPECT_EQ(detector.wait(30s), 0);
  EXPECT_THAT(detector.stderr_text(), HasSubstr(std::to_string(tracked) + " aircraft tracked at the end; " +
                                                std::to_string(pushed_out) + " pushed out to make room (at most " +
                                                std::to_string(max_aircraft) + " kept), 0 forgotten idle"));
  return ids;
}

TEST(Detector, AnAircraftPushedOutByNewIdsStartsAfreshWithinItsBound) {
  // GIVEN the quick model (a window of several states)
  TempDir tmp;
  const std::string model_path = train_quick_model(tmp);
  const auto model = updraft::learning::load_checkpoint(model_path);
  ASSERT_GE(model.classifier.spec.window, 2u);
  // WHEN b and c come between a's states, in a detector that keeps 3 aircraft
  // THEN a's window fills and it is detected (z pushes b out)
  EXPECT_EQ(detected_after_crowding(model_path, model, kDomain + 3, 3, 3, 1), (std::set<std::string>{"a", "z"}));
  // WHEN the detector keeps 2: c pushes a out, and a starts afresh (its window one state
  // long); a pushes b out, z pushes c out
  EXPECT_EQ(detected_after_crowding(model_path, model, kDomain + 3, 2, 2, 3), (std::set<std::string>{"z"}));
}

TEST(Detector, AReaderThatMatchesAfterItsFirstThousandsOfDetectionsGetsEveryOne) {
  // GIVEN a netto detector that has called every state of a replayed flight (2 469 fixes),
  // written before any reader of detections was there: as a detector's burst over the flight
  // states' history is written before the readers have matched its new writer (an hour under
  // faults lost the first 48 of 1 048 so, from a history of 1 000)
  const std::string domain = std::to_string(kDomain + 4);
  const std::string igc = UPDRAFT_SOURCE_DIR "/deploy/flights/olsztyn.igc";
  // (its "rising" confirmed after 5 s, which its detections' model id says)
  Subprocess detector({kBin + "/updraft-detector", kQuick, "--method", "netto", "--polar", "105:0.66,150:1.05,200:2.00",
                       "--confirm-s", "5", "--domain", domain});
  std::string out, err;
  ASSERT_EQ(run_command({kBin + "/updraft", "replay", igc, "--speed", "5000", "--domain", domain}, &out, &err), 0) << err;
  // WHEN a reader matches it then
  Subprocess detections({kBin + "/updraft", "echo", "detections", "--writer", "--domain", domain, "--count", "2400"});
  // THEN it gets the first 2 400 of them, from the writer's first sample on, none missing
  ASSERT_EQ(detections.wait(60s), 0) << detections.stderr_text() << detector.stderr_text();
  std::vector<std::uint64_t> sequence;
  std::istringstream lines(detections.stdout_text());
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    const auto j = nlohmann::json::parse(line);
    sequence.push_back(j["sequence"].get<std::uint64_t>());
    EXPECT_THAT(j["sample"]["model_id"].get<std::string>(), HasSubstr(", rising confirmed after 5 s")) << line;
  }
  ASSERT_EQ(sequence.size(), 2400u);
  for (std::size_t i = 0; i < sequence.size(); ++i) ASSERT_EQ(sequence[i], i + 1) << "the writer's " << i + 1 << "th";
  detector.signal(SIGTERM);
  EXPECT_EQ(detector.wait(30s), 0);
}

TEST(Detector, AReplayedRealFlightThroughTheThermalEkf) {
  // GIVEN the thermal EKF detector with a standard-class polar and the settings of a file (as
  // `updraft benchmark` writes them), and two shell subscribers
  const std::string domain = std::to_string(kDomain + 1);
  const std::string igc = UPDRAFT_SOURCE_DIR "/deploy/flights/olsztyn.igc";
  TempDir tmp;
  const std::string settings = tmp.path() + "/settings.textproto";
  std::ofstream(settings) << "method { method: \"ekf\" trigger_m_s: 0.9 mccready_m_s: -0.6 }\n";
  // (a file without the method's settings is refused, naming both)
  std::string out, err;
  std::ofstream(tmp.path() + "/netto.textproto") << "method { method: \"netto\" threshold_m_s: 0.9 }\n";
  EXPECT_EQ(run_command({kBin + "/updraft-detector", kQuick, "--method", "ekf", "--settings", tmp.path() + "/netto.textproto",
                         "--domain", domain},
                        &out, &err),
            2);
  EXPECT_THAT(err, HasSubstr(tmp.path() + "/netto.textproto: no settings for method ekf; it has settings for netto"));
  // (and with --confirm-s, which the file holds, refused too)
  EXPECT_NE(run_command({kBin + "/updraft-detector", kQuick, "--method", "ekf", "--settings", settings, "--confirm-s", "5",
                         "--domain", domain},
                        &out, &err),
            0);
  EXPECT_THAT(err, HasSubstr("excludes"));
  Subprocess detector({kBin + "/updraft-detector", kQuick, "--method", "ekf", "--polar", "105:0.66,150:1.05,200:2.00",
                       "--settings", settings, "--domain", domain});
  Subprocess detections({kBin + "/updraft", "echo", "detections", "--domain", domain, "--count", "400"});
  Subprocess thermals({kBin + "/updraft", "echo", "thermals", "--domain", domain, "--count", "20"});
  // (Both read TRANSIENT_LOCAL: the detector keeps its last 1000 of each for late readers.)
  // WHEN the log is replayed 5 000 times faster than it was flown (4.9 h in 3.5 s, a pace
  // the EKF keeps up with; the replay's start waits until the detector has acknowledged its
  // first state, so none is sent before the detector's side of the match)
  ASSERT_EQ(run_command({kBin + "/updraft", "replay", igc, "--speed", "5000", "--domain", domain}, &out, &err), 0) << err;
  EXPECT_THAT(err, HasSubstr("as aircraft BL"));  // the log's competition id
  // THEN detections carry the log's own times (2011-09-02 UTC) and the method's id, and the
  // EKF's estimates of the thermals it circled arrive on updraft/thermals
  ASSERT_EQ(detections.wait(60s), 0) << detections.stderr_text();
  ASSERT_EQ(thermals.wait(60s), 0) << thermals.stderr_text();
  const std::uint64_t day_us = 15219ULL * 86400ULL * 1000000ULL;  // 2011-09-02 00:00 UTC
  std::size_t lines = 0;
  std::istringstream d_lines(detections.stdout_text());
  for (std::string line; std::getline(d_lines, line);) {
    if (line.empty()) continue;
    ++lines;
    EXPECT_THAT(line, HasSubstr("\"aircraft_id\":\"BL\""));
    EXPECT_THAT(line, HasSubstr("\"model_id\":\"ekf(trigger 0.9 m/s, McCready -0.6 m/s"));
    const auto at = line.find("\"time_us\":");
    ASSERT_NE(at, std::string::npos) << line;
    const auto t_us = std::stoull(line.substr(at + 10));
    EXPECT_GE(t_us, day_us + 10ULL * 3600ULL * 1000000ULL) << line;  // the log starts 10:24 UTC
    EXPECT_LT(t_us, day_us + 86400ULL * 1000000ULL) << line;
  }
  EXPECT_EQ(lines, 400u);
  std::size_t estimates = 0;
  std::istringstream t_lines(thermals.stdout_text());
  for (std::string line; std::getline(t_lines, line);) {
    if (line.empty()) continue;
    ++estimates;
    EXPECT_THAT(line, HasSubstr("\"method\":\"ekf\""));
    // A thermal the flight circled: within the flight's area (it spans about 70 x 35 km
    // around its first fix), lift at its centre, and a radius no smaller than AP_Soaring's.
    const auto j = nlohmann::json::parse(line);
    EXPECT_LT(std::abs(j["x_m"].get<double>()), 50000.0) << line;
    EXPECT_LT(std::abs(j["y_m"].get<double>()), 30000.0) << line;
    EXPECT_GT(j["strength_m_s"].get<double>(), 0.0) << line;
    EXPECT_GE(j["radius_m"].get<double>(), 40.0) << line;
    EXPECT_GT(j["covariance"][0].get<double>(), 0.0) << line;  // var(W)
  }
  EXPECT_EQ(estimates, 20u);
  detector.signal(SIGTERM);
  ASSERT_EQ(detector.wait(30s), 0);
  EXPECT_THAT(detector.stderr_text(), HasSubstr("method ekf: ekf(trigger 0.9 m/s, McCready -0.6 m/s"));
  EXPECT_THAT(detector.stderr_text(), HasSubstr("dropped 0 flight states"));  // NaN alpha is "not measured"
}
