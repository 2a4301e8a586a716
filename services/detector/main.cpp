// updraft-detector: runs one detection method on live flight states and publishes one
// thermal detection per aircraft and step on "updraft/detections", and the thermal's
// estimate on "updraft/thermals" where the method makes one. It reads only what the
// aircraft measures, never the air's truth. The methods live in common/detection.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <filesystem>

#include <map>
#include <memory>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "pipeline/service.h"
#include "detection/detectors.h"
#include "experiment/detector_settings.h"
#include "experiment/output.h"
#include "learning/classifier.h"
#include "util/error.h"
#include "util/recent_map.h"

namespace {

namespace dds = updraft::dds;
namespace pipeline = updraft::pipeline;
namespace msg = updraft::msg;
namespace detection = updraft::detection;
namespace learning = updraft::learning;

struct DetectorOptions {
  std::string method = detection::kDefaultMethodName;
  std::string model;
  std::string polar;  ///< "KMH:SINK,KMH:SINK,KMH:SINK"; empty = fitted to the experiment's aircraft
  bool ros_naming = false;
  std::size_t max_aircraft = 100'000;  ///< per-aircraft state kept; past it the one heard of longest ago goes
  double confirm_s = 0.0;              ///< detection::DetectorOptions::confirm_s
  std::string settings;                ///< a settings file (experiment/detector_settings.h): its entry for the method
};

template <class T>
std::optional<dds::TopicNaming> naming_for(const DetectorOptions& o) {
  if (!o.ros_naming) return std::nullopt;
  return dds::ros_naming(dds::Topic<T>::kName, typename dds::Topic<T>::PubSubType().getName());
}

/// The neuron needs no polar; the others take --polar or the experiment's aircraft's.
std::optional<detection::SinkPolar> polar_of(const DetectorOptions& o, const updraft::experiment::ExperimentSpec& spec) {
  if (o.polar.empty() && (o.method == "neuron" || o.method == "mlp")) return std::nullopt;  // learned: netto needs one
  if (o.polar.empty()) return detection::SinkPolar::from_aircraft(spec.aircraft);
  return detection::SinkPolar::parse(o.polar, "--polar");
}

/// The settings file, checked, with an entry for the method (else InputError naming what it has).
updraft::experiment::DetectorSettingsFile settings_for(const DetectorOptions& o) {
  auto file = updraft::experiment::load_detector_settings(o.settings);
  if (!file.find(detection::method_from_name(o.method)))
    throw updraft::InputError(
        fmt::format("{}: no settings for method {}; it has settings for {}", o.settings, o.method, file.method_names()));
  return file;
}

detection::DetectorOptions detector_options(const DetectorOptions& o, const updraft::experiment::ExperimentSpec& spec) {
  detection::DetectorOptions d;
  d.method = detection::method_from_name(o.method);
  d.certainty_tolerance = spec.proto.sweep().certainty_tolerance();
  d.confirm_s = o.confirm_s;
  if (!o.model.empty()) d.model = learning::load_checkpoint(o.model);
  if (!o.settings.empty()) {
    if (!updraft::experiment::apply_settings(settings_for(o), d))
      throw updraft::InputError(fmt::format("{}: no settings for method {}", o.settings, o.method));
    spdlog::info("settings from {}: {}", o.settings, updraft::experiment::settings_of(d, "").ShortDebugString());
  }
  return d;
}

class Detector {
 public:
  Detector(pipeline::ServiceContext& ctx, const DetectorOptions& options)
      : ctx_(ctx),
        options_(detector_options(options, ctx.spec)),
        polar_(polar_of(options, ctx.spec)),
        probe_(detection::make_detector(options_, polar_ ? &*polar_ : nullptr)),
        aircraft_(options.max_aircraft, std::chrono::minutes(5)),
        max_aircraft_(options.max_aircraft),
        detections_(ctx.participant, {}, dds::Topic<msg::ThermalDetection>::kProfile,
                    naming_for<msg::ThermalDetection>(options)),
        thermals_(ctx.participant, {}, dds::Topic<msg::ThermalEstimate>::kProfile,
                  naming_for<msg::ThermalEstimate>(options)),
        states_(ctx.participant, [this](const msg::LiveFlightState& s, const auto& info) { on_state(s, info); }) {
    if (options.ros_naming) {
      const auto n = *naming_for<msg::ThermalDetection>(options);
      spdlog::info("ROS 2 naming: detections on topic {} as type {}", n.topic, n.type);
    }
    spdlog::info("method {}: {}", options.method, probe_->id());
    if (options_.model && options_.model->detector) {
      const auto& d = *options_.model->detector;
      spdlog::info("model {}: a learned {} detector, rising above {:.2f} until below {:.2f}, sinking below {:.2f}",
                   options_.model->model_id, learning::detector_kind_name(d.kind), d.rising_on, d.rising_off,
                   d.sinking_below);
    } else if (options_.model) {
      const auto& spec = options_.model->classifier.spec;
      spdlog::info("model {} ({} inputs: {} features x {} samples), certain within {} of +-1",
                   options_.model->model_id, spec.input_count(), spec.features.size(), spec.window,
                   options_.certainty_tolerance);
    }
    if (polar_) {
      const auto [a, b, c] = polar_->coefficients();
      spdlog::info("sink polar {:.5f} V^2 {:+.4f} V {:+.3f} m/s: minimum sink {:.2f} m/s at {:.1f} m/s", a, b, c,
                   polar_->min_sink_m_s(), polar_->min_sink_airspeed_m_s());
    }
  }

  int run() {
    inbox_.serve([this](const Received& r) { detect(r.state, r.source_time); });
    // Stopped: what was published still reaches every matched reader (a sample lost on a
    // busy host is repaired from the writer's history, which goes with the process).
    const bool acked = detections_.wait_for_acknowledgments(std::chrono::seconds(2)) &&
                       thermals_.wait_for_acknowledgments(std::chrono::seconds(1));
    if (!acked) spdlog::warn("stopping before every reader acknowledged the last detections (2 s)");
    spdlog::info("published {} detections and {} thermal estimates; dropped {} flight states", published_,
                 estimates_, drops_.total());
    spdlog::info("{} aircraft tracked at the end; {} pushed out to make room (at most {} kept), {} forgotten idle",
                 aircraft_.size(), aircraft_.evicted(), max_aircraft_, forgotten_);
    return 0;
  }

 private:
  struct Received {
    msg::LiveFlightState state;
    eprosima::fastrtps::Time_t source_time;  ///< when its writer wrote it
  };
  struct PerAircraft {
    std::unique_ptr<detection::Detector> detector;
    std::uint64_t last_time_us = 0;
    std::size_t missing_reported = 0;
  };

  void on_state(const msg::LiveFlightState& s, const eprosima::fastdds::dds::SampleInfo& info) {
    if (!drops_.admit(dds::check(s), info, "a flight state")) return;
    eprosima::fastrtps::Time_t source_time;
    source_time.seconds = info.source_timestamp.seconds();
    source_time.nanosec = info.source_timestamp.nanosec();
    inbox_.push({s, source_time});
  }

  /// A detection is stamped with the source time of the newest flight state it used: a
  /// reader's reception time minus it is the latency from measurement to detection.
  void detect(const msg::LiveFlightState& s, const eprosima::fastrtps::Time_t& source_time) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_forget_ > std::chrono::seconds(10)) {
      forgotten_ += aircraft_.forget_idle(now);
      last_forget_ = now;
    }
    auto& a = aircraft_.use(s.aircraft_id(), now);
    if (!a.detector || s.time_us() <= a.last_time_us) a.detector = detection::make_detector(options_, polar_ ? &*polar_ : nullptr);  // a new flight
    a.last_time_us = s.time_us();
    detection::Observation o;
    o.t_s = static_cast<double>(s.time_us()) * 1e-6;
    o.x_m = s.x_m();
    o.y_m = s.y_m();
    o.z_m = s.z_m();
    o.m = dds::measurement_of(s);
    o.te_compensated = true;  // see LiveFlightState.vertical_speed_m_s
    const auto call = a.detector->observe(o);
    if (a.detector->missing_count() > a.missing_reported) {
      const auto missing = a.detector->missing_inputs();
      std::string list;
      for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
      spdlog::info("aircraft {} lacks {}: the {} method runs without", s.aircraft_id(), list,
                   detection::method_name(options_.method));
      a.missing_reported = missing.size();
    }
    if (!call) return;
    msg::ThermalDetection d;
    d.aircraft_id(s.aircraft_id());
    d.time_us(s.time_us());
    d.measured_time_us(s.time_us());
    d.verdict(static_cast<std::uint8_t>(call->verdict));
    d.output(call->output);
    d.confidence(std::abs(call->output));
    d.model_id(a.detector->id());
    if (detections_.write(d, source_time)) {
      ++published_;
    } else {
      spdlog::warn("detection for {} at {} us not written (readers lagging)", s.aircraft_id(), s.time_us());
    }
    if (!call->thermal) return;
    msg::ThermalEstimate e;
    e.aircraft_id(s.aircraft_id());
    e.time_us(s.time_us());
    e.method(detection::method_name(options_.method));
    e.x_m(call->thermal->x_m);
    e.y_m(call->thermal->y_m);
    e.strength_m_s(call->thermal->strength_m_s);
    e.radius_m(call->thermal->radius_m);
    for (int i = 0; i < 16; ++i)
      e.covariance()[static_cast<std::size_t>(i)] =
          call->thermal->covariance ? (*call->thermal->covariance)(i / 4, i % 4) : detection::kNotMeasured;
    if (!dds::check(e) && thermals_.write(e, source_time)) ++estimates_;
  }

  pipeline::ServiceContext& ctx_;
  const detection::DetectorOptions options_;
  const std::optional<detection::SinkPolar> polar_;
  const std::unique_ptr<detection::Detector> probe_;  ///< checks the options at start
  dds::DropLog drops_;
  /// Per aircraft id; ids come from any writer, so bounded: an aircraft not heard of for
  /// 5 min is forgotten (a new flight if it comes back), and past --max-aircraft the one
  /// heard of longest ago makes room.
  updraft::RecentMap<PerAircraft> aircraft_;
  const std::size_t max_aircraft_;
  std::chrono::steady_clock::time_point last_forget_{};
  std::uint64_t forgotten_ = 0;
  std::uint64_t published_ = 0;
  std::uint64_t estimates_ = 0;
  dds::Inbox<Received> inbox_{ctx_.stop};
  dds::Writer<msg::ThermalDetection> detections_;
  dds::Writer<msg::ThermalEstimate> thermals_;
  dds::Reader<msg::LiveFlightState> states_;  // last: destroyed first
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  DetectorOptions detector;
  CLI::App app{"updraft-detector: live thermal detections from flight states"};
  updraft::dds::add_service_options(app, options);
  app.add_option("--method", detector.method,
                 "learned (a learned detector's --model; without one, the shipped one is trained first), netto, "
                 "ekf, locator, neuron (the paper's network, needs --model) or mlp (a --model with a hidden layer)")
      ->capture_default_str()
      ->check(CLI::IsMember(updraft::detection::method_names()));
  app.add_option("--model", detector.model,
                 "model checkpoint (model.pb): for learned, of a detector-training experiment (deploy/experiments/"
                 "learned.textproto); for neuron and mlp, of the paper's sweep")
      ->check(CLI::ExistingFile);
  app.add_option("--polar", detector.polar,
                 "speed polar for the netto-based methods, three AIRSPEED_KMH:SINK_M_S points "
                 "(default: fitted to the experiment's aircraft)");
  auto* confirm = app.add_option("--confirm-s", detector.confirm_s,
                                 "seconds the method must say \"rising\" without a break before it is called (0: at once); "
                                 "`updraft benchmark` reports the one each method's search chose on real validation logs")
                       ->capture_default_str()
                       ->check(CLI::Range(0.0, 600.0));
  app.add_option("--settings", detector.settings,
                 "the method's settings from a file (`updraft benchmark` writes settings-simulated.textproto, "
                 "settings-real.textproto and settings-real-target.textproto; schema DetectorSettings in idl/experiment.proto)")
      ->check(CLI::ExistingFile)
      ->excludes(confirm);
  app.add_option("--max-aircraft", detector.max_aircraft,
                 "aircraft whose state is kept (ids come from any writer); past it, the one heard of longest ago "
                 "starts afresh when heard of again")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{10'000'000}));
  app.add_flag("--ros-naming", detector.ros_naming,
               "publish as ROS 2 expects: topics rt/updraft/detections and rt/updraft/thermals, types "
               "updraft::msg::dds_::ThermalDetection_ and ThermalEstimate_");
  CLI11_PARSE(app, argc, argv);
  if (!updraft::dds::one_experiment(options, "updraft-detector")) return 2;
  // The learned detector without a model trains the shipped one first (about 2 s), so that
  // the default runs on a fresh clone; the paper's networks need theirs named.
  struct Trained {  // the folder it is trained into, removed when the detector exits
    std::filesystem::path dir;
    void remove() {
      std::error_code ec;
      if (!dir.empty()) std::filesystem::remove_all(dir, ec);
      dir.clear();
    }
    ~Trained() { remove(); }
  } trained;
  // A settings file is checked before any model is trained or participant made.
  if (!detector.settings.empty()) {
    try {
      (void)settings_for(detector);
    } catch (const updraft::InputError& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return 2;
    }
  }
  if (detector.model.empty() && detector.method == "learned") {
    trained.dir = std::filesystem::temp_directory_path() / fmt::format("updraft-detector.{}", getpid());
    detector.model = updraft::experiment::train_model(updraft::experiment::shipped_experiment("learned"), trained.dir.string());
  } else if (detector.model.empty() && detection::method_needs_model(detection::method_from_name(detector.method))) {
    fmt::print(stderr, "error: --method {} needs --model: the model.pb of a sweep (updraft sweep --in-process "
                       "deploy/experiments/quick.textproto)\n", detector.method);
    return 2;
  }
  const int rc = updraft::pipeline::run_service("updraft-detector", options,
                                           [&](updraft::pipeline::ServiceContext& ctx) { return Detector(ctx, detector).run(); });
  trained.remove();  // exit_fast destroys nothing of main's: the trained model's folder goes now
  updraft::dds::exit_fast(rc);
}
