// updraft-detector: runs a trained network on live flight states and publishes one
// thermal detection per aircraft and step on "updraft/detections". It reads only what the
// aircraft measures, never the air's truth.
#include <spdlog/spdlog.h>

#include <deque>
#include <map>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "learning/classifier.h"
#include "learning/metrics.h"

namespace {

namespace dds = updraft::dds;
namespace msg = updraft::msg;
namespace learning = updraft::learning;
namespace physics = updraft::physics;

struct DetectorOptions {
  std::string model;
  bool ros_naming = false;
};

std::optional<dds::TopicNaming> naming_for(const DetectorOptions& o) {
  if (!o.ros_naming) return std::nullopt;
  return dds::ros_naming(dds::Topic<msg::ThermalDetection>::kName,
                         msg::ThermalDetectionPubSubType().getName());
}

class Detector {
 public:
  Detector(dds::ServiceContext& ctx, const DetectorOptions& options)
      : ctx_(ctx),
        model_(learning::load_checkpoint(options.model)),
        tolerance_(ctx.spec.proto.sweep().certainty_tolerance()),
        detections_(ctx.participant, {}, dds::Topic<msg::ThermalDetection>::kProfile, naming_for(options)),
        states_(ctx.participant, [this](const msg::LiveFlightState& s, const auto& info) { on_state(s, info); }) {
    if (options.ros_naming) {
      const auto n = *naming_for(options);
      spdlog::info("ROS 2 naming: detections on topic {} as type {}", n.topic, n.type);
    }
    spdlog::info("model {} ({} inputs: {} features x {} samples), certain within {} of +-1", model_.model_id,
                 model_.classifier.spec.input_count(), model_.classifier.spec.features.size(),
                 model_.classifier.spec.window, tolerance_);
  }

  int run() {
    inbox_.serve([this](const Received& r) { detect(r.state, r.source_time); });
    spdlog::info("published {} detections; dropped {} flight states", published_, drops_.total());
    return 0;
  }

 private:
  struct Measured {
    physics::FlightMeasurement m;
    std::uint64_t time_us;
  };

  struct Received {
    msg::LiveFlightState state;
    eprosima::fastrtps::Time_t source_time;  ///< when its writer wrote it
  };

  void on_state(const msg::LiveFlightState& s, const eprosima::fastdds::dds::SampleInfo& info) {
    if (!drops_.admit(dds::check(s), info, "a flight state")) return;
    eprosima::fastrtps::Time_t source_time;
    source_time.seconds = info.source_timestamp.seconds();
    source_time.nanosec = info.source_timestamp.nanosec();
    inbox_.push({s, source_time});
  }

  /// A detection is stamped with the source time of the newest flight state in its window:
  /// a reader's reception time minus it is the latency from measurement to detection.
  void detect(const msg::LiveFlightState& s, const eprosima::fastrtps::Time_t& source_time) {
    const auto& spec = model_.classifier.spec;
    auto& window = windows_[s.aircraft_id()];
    if (!window.empty() && s.time_us() <= window.back().time_us) window.clear();  // a new flight, or out of order
    window.push_back({dds::measurement_of(s), s.time_us()});
    if (window.size() > spec.window) window.pop_front();
    if (window.size() < spec.window) return;  // the network needs a full window
    std::vector<physics::FlightMeasurement> samples;
    for (const auto& w : window) samples.push_back(w.m);
    Eigen::VectorXd x(static_cast<Eigen::Index>(spec.input_count()));
    learning::fill_inputs(spec, samples.data(), x);
    const double y = model_.classifier.output(x);
    msg::ThermalDetection d;
    d.aircraft_id(s.aircraft_id());
    d.time_us(s.time_us());
    d.measured_time_us(s.time_us());
    d.verdict(static_cast<std::uint8_t>(learning::classify(y, tolerance_)));
    d.output(y);
    d.confidence(std::abs(y));
    d.model_id(model_.model_id);
    if (detections_.write(d, source_time)) {
      ++published_;
    } else {
      spdlog::warn("detection for {} at {} us not written (readers lagging)", s.aircraft_id(), s.time_us());
    }
  }

  dds::ServiceContext& ctx_;
  const learning::Model model_;
  const double tolerance_;
  dds::DropLog drops_;
  std::map<std::string, std::deque<Measured>> windows_;
  std::uint64_t published_ = 0;
  dds::Inbox<Received> inbox_{ctx_.stop};
  dds::Writer<msg::ThermalDetection> detections_;
  dds::Reader<msg::LiveFlightState> states_;  // last: destroyed first
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  DetectorOptions detector;
  CLI::App app{"updraft-detector: live thermal detections from flight states"};
  updraft::dds::add_service_options(app, options);
  app.add_option("--model", detector.model, "model checkpoint written by a sweep (model.pb)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_flag("--ros-naming", detector.ros_naming,
               "publish detections as ROS 2 expects: topic rt/updraft/detections, type updraft::msg::dds_::ThermalDetection_");
  CLI11_PARSE(app, argc, argv);
  return updraft::dds::run_service("updraft-detector", options,
                          [&](updraft::dds::ServiceContext& ctx) { return Detector(ctx, detector).run(); });
}
