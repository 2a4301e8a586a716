#include "live.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <memory>
#include <nlohmann/json.hpp>

#include "dds/pubsub.h"
#include "dds/security.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "experiment/output.h"
#include "simulation/scoring.h"
#include "experiment/sweep.h"
#include "learning/classifier.h"
#include "report/live_report.h"
#include "report/tables.h"
#include "util/error.h"
#include "util/histogram.h"
#include "util/last_event.h"
#include "util/subprocess.h"
#include "web.h"
#include "bridge.h"

namespace updraft::cli {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

/// The live flight's model: the checkpoint given, or one trained first where the method
/// needs one; and the angle of attack the glider flies at (the paper's network's, when it
/// has one; else the glider's own default).
struct LiveModel {
  std::string path;
  std::optional<learning::Model> model;
  std::optional<double> alpha_deg;
};

LiveModel live_model(const LiveOptions& options, const std::string& out_dir) {
  LiveModel m;
  const auto method = detection::method_from_name(options.method);
  m.path = options.model;
  if (m.path.empty() && detection::method_needs_model(method))
    m.path = experiment::train_shipped_model(method == detection::Method::kLearned ? "learned" : "quick", out_dir);
  if (!m.path.empty()) m.model = learning::load_checkpoint(m.path);
  if (m.model && !m.model->detector) m.alpha_deg = m.model->provenance.alpha_deg;
  return m;
}

/// Records the air's truth and the detections, as any other program on the domain could.
class LiveRecorder {
 public:
  LiveRecorder(dds::Participant& participant, const std::optional<dds::TopicNaming>& naming)
      : air_(
            participant, [this](const msg::LiveAirBatch& a, const auto& info) { on_air(a, info); },
            {"glider.*"}),  // every fleet's partition (and what permissions grant)
        detections_(
            participant, [this](const msg::ThermalDetection& d, const auto& info) { on_detection(d, info); }, {}, {},
            dds::Topic<msg::ThermalDetection>::kProfile, naming) {}

  /// Waits for the detector's writer; false if none came within `timeout`.
  bool wait_for_detector(std::chrono::milliseconds timeout) { return detections_.wait_for_writers(1, timeout); }
  /// Waits till no detection came for `quiet` (`bound` at most): the last are on their way.
  void wait_quiet(std::chrono::milliseconds quiet, std::chrono::milliseconds bound) { last_detection_.wait_quiet(quiet, bound); }

  /// What was received, once the flight is over.
  std::map<std::string, report::LiveTrack>& tracks() { return tracks_; }
  const DurationHistogram& latency() const { return latency_; }
  std::mutex& mutex() { return mutex_; }

 private:
  template <class Info>
  void on_air(const msg::LiveAirBatch& a, const Info& info) {
    if (!drops_.admit(dds::check(a), info, "live air")) return;
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < a.aircraft_id().size() && i < a.vertical_m_s().size(); ++i) {
      tracks_[a.aircraft_id()[i]].truth.push_back({static_cast<double>(a.time_us()) / 1e6, a.vertical_m_s()[i]});
    }
  }
  template <class Info>
  void on_detection(const msg::ThermalDetection& d, const Info& info) {
    if (!drops_.admit(dds::check(d), info, "a detection")) return;
    std::lock_guard lock(mutex_);
    // The detector stamps a detection with its newest input's source time (detections.idl).
    latency_.add(dds::seconds_of(info.reception_timestamp) - dds::seconds_of(info.source_timestamp));
    auto& t = tracks_[d.aircraft_id()];
    t.detections.push_back({static_cast<double>(d.measured_time_us()) / 1e6, static_cast<learning::Verdict>(d.verdict())});
    t.outputs.push_back(d.output());
    last_detection_.mark();
  }

  std::mutex mutex_;
  std::map<std::string, report::LiveTrack> tracks_;
  DurationHistogram latency_;  // flight state written -> its detection received here
  LastEvent last_detection_;   // marked by the reader's thread, read by the command's
  dds::DropLog drops_;
  // The air's truth goes to each glider process's partition: read them all.
  dds::Reader<msg::LiveAirBatch> air_;
  dds::Reader<msg::ThermalDetection> detections_;
};

/// Waits till `count` readers of `topic` (other programs') are discovered; false if stopped
/// first. Discovered, not yet matched with the detector's writer: that follows within
/// milliseconds, and its history (TRANSIENT_LOCAL, the last 1000 detections) covers it.
bool wait_for_subscribers(dds::Participant& participant, const std::string& topic, unsigned count, dds::StopSignal& stop) {
  spdlog::info("live: waiting for {} subscriber(s) of {} before the flight", count, topic);
  auto logged = std::chrono::steady_clock::now();
  while (participant.remote_readers(topic) < static_cast<int>(count)) {
    if (stop.wait_for(50ms)) return false;
    if (std::chrono::steady_clock::now() - logged > 10s) {
      logged = std::chrono::steady_clock::now();
      spdlog::info("live: {} of {} subscriber(s) of {} so far", participant.remote_readers(topic), count, topic);
    }
  }
  return true;
}

/// The web view and the Foxglove bridge, on the command's participant, where asked for.
struct Viewers {
  std::unique_ptr<WebServer> web;
  std::unique_ptr<FoxgloveBridge> foxglove;
};

Viewers start_viewers(dds::Participant& participant, const LiveOptions& options) {
  Viewers v;
  if (options.web_port > 0) {
    WebOptions w;
    w.port = options.web_port;
    w.bind = options.web_bind;
    w.ros_naming = options.ros_naming;
    v.web = std::make_unique<WebServer>(participant, w);
    spdlog::info("live: web view at {}", v.web->url());
  }
  if (options.foxglove_port) {
    BridgeOptions b;
    b.port = *options.foxglove_port;
    b.bind = options.web_bind;
    v.foxglove = std::make_unique<FoxgloveBridge>(participant, b);
    spdlog::info("live: Foxglove WebSocket at {}", v.foxglove->url());
  }
  return v;
}

}  // namespace

int run_live(const LiveOptions& options) {
  dds::StopSignal stop;
  const auto spec = experiment::load_experiment(options.experiment);
  const std::string out_dir = options.out_dir.empty() ? "out/" + spec.name() + "-live" : options.out_dir;
  const LiveModel model = live_model(options, out_dir);
  const int domain = dds::resolve_domain_id(options.domain);
  const std::string qos = dds::resolve_profiles_file(options.qos);
  const std::string bin = executable_dir();
  const std::string logs = out_dir + ".logs";
  fs::create_directories(logs);

  const auto security = dds::security_for(options.security, "subscriber");
  dds::Participant participant(domain, qos, "updraft-live", security ? &*security : nullptr);
  std::optional<dds::TopicNaming> naming;
  if (options.ros_naming) {
    naming = dds::ros_naming(dds::Topic<msg::ThermalDetection>::kName, msg::ThermalDetectionPubSubType().getName());
  }
  LiveRecorder recorder(participant, naming);
  const Viewers viewers = start_viewers(participant, options);

  std::vector<std::string> common{options.experiment, "--domain", std::to_string(domain), "--qos", qos};
  if (!options.security.empty()) common.insert(common.end(), {"--security", options.security});
  auto start = [&](const std::string& name, std::vector<std::string> argv) {
    argv.insert(argv.begin() + 1, common.begin(), common.end());
    SpawnOptions o;
    o.output = SpawnOptions::Output::kLogFile;
    o.log_file = logs + "/" + name + ".log";
    return std::make_unique<Subprocess>(argv, o);
  };
  auto atmosphere = start("atmosphere", {bin + "/updraft-atmosphere", "--live"});
  std::vector<std::string> detector_args{bin + "/updraft-detector", "--method", options.method};
  if (model.model) detector_args.insert(detector_args.end(), {"--model", model.path});
  if (!options.polar.empty()) detector_args.insert(detector_args.end(), {"--polar", options.polar});
  if (options.ros_naming) detector_args.push_back("--ros-naming");
  auto detector = start("detector", detector_args);
  if (!recorder.wait_for_detector(30s)) throw std::runtime_error("the detector did not come up; see " + logs);
  if (options.wait_subscribers > 0 &&
      !wait_for_subscribers(participant, naming ? naming->topic : dds::Topic<msg::ThermalDetection>::kName,
                            options.wait_subscribers, stop)) {
    for (auto* p : {atmosphere.get(), detector.get()}) p->stop(10s);
    return 130;
  }
  // All gliders in one fleet process (one sample per step each way, however many fly).
  std::vector<std::string> glider_args{bin + "/updraft-glider", "--live", "--fleet", std::to_string(options.gliders),
                                       "--name", "gliders"};
  if (model.alpha_deg) glider_args.insert(glider_args.end(), {"--alpha-deg", fmt::format("{}", *model.alpha_deg)});
  if (options.real_time_factor) {
    glider_args.insert(glider_args.end(), {"--real-time-factor", fmt::format("{}", *options.real_time_factor)});
  }
  auto gliders = start("gliders", glider_args);
  spdlog::info("live: {} glider(s){}, method {}{}; logs in {}", options.gliders,
               model.alpha_deg ? fmt::format(" at alpha {} deg", *model.alpha_deg) : "", options.method,
               model.model ? ", model " + model.model->model_id : "", logs);
  while (gliders->running()) {
    if (stop.wait_for(100ms)) gliders->signal(SIGTERM);
  }
  const bool failed = *gliders->exit_code() != 0;
  // The last detections are on their way: wait until none came for a second (10 s at most).
  recorder.wait_quiet(1s, 10s);
  for (auto* p : {atmosphere.get(), detector.get()}) p->signal(SIGTERM);
  for (auto* p : {atmosphere.get(), detector.get()}) p->stop(10s);
  if (stop.stop_requested()) return 130;
  if (failed) {
    spdlog::error("the glider fleet failed; logs in {}", logs);
    return 1;
  }

  report::LiveRun run{spec.name(), options.method, model.model ? std::optional(model.model->model_id) : std::nullopt,
                      model.alpha_deg, spec.proto.live().core_threshold_m_s(), options.gliders};
  std::lock_guard lock(recorder.mutex());
  auto& tracks = recorder.tracks();
  report::write_live_report(run, tracks, recorder.latency(), out_dir);
  // The services' logs go with the results (the glider's says whether it kept real time).
  fs::remove_all(fs::path(out_dir) / "logs");
  fs::rename(logs, fs::path(out_dir) / "logs");
  if (options.plots && !tracks.empty()) {
    report::plot("plot_live.py", {(fs::path(out_dir) / fmt::format("flight_{}.csv", tracks.begin()->first)).string()},
                 (fs::path(out_dir) / "logs").string());
  }
  spdlog::info("live run scored; results in {}", out_dir);
  return 0;
}

namespace {

CommandRun add_live(CLI::App& app) {
  auto options = std::make_shared<LiveOptions>();
  options->experiment = std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/quick.textproto";
  auto no_plots = std::make_shared<bool>(false);
  auto* c = app.add_subcommand("live", "fly gliders through a thermal field and score live detections");
  c->add_option("experiment", options->experiment, "experiment file (its live { } block)")->capture_default_str();
  c->add_option("--model", options->model,
                "model checkpoint for learned, neuron and mlp (default: train one first: deploy/experiments/learned.textproto, "
                "or the quick preset)");
  c->add_option("--gliders", options->gliders, "gliders flying at once (one fleet process)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 100000u));
  c->add_option("--out", options->out_dir, "output folder (default out/<experiment name>-live)");
  add_dds_options(*c, options->domain, options->qos);
  c->add_option("--secure", options->security, "every process under DDS-Security with the PKI in this folder (updraft pki init)")
      ->check(CLI::ExistingDirectory);
  c->add_flag("--ros-naming", options->ros_naming, "publish detections under ROS 2 names");
  c->add_option("--wait-subscribers", options->wait_subscribers,
                "fly only once this many readers of the detections topic (other programs') are discovered")
      ->capture_default_str();
  c->add_option("--method", options->method, "the detector's method: netto, ekf, locator, learned, neuron or mlp")
      ->capture_default_str()
      ->check(CLI::IsMember(detection::method_names()));
  c->add_option("--polar", options->polar,
                "speed polar for netto, ekf and locator: three AIRSPEED_KMH:SINK_M_S points (default: fitted to the aircraft)");
  c->add_flag("--no-plots", *no_plots, "skip the flight plot");
  c->add_option("--web", options->web_port, "serve the live web view on this port while flying")->check(CLI::Range(1, 65535));
  c->add_option("--real-time-factor", options->real_time_factor,
                "simulated seconds per wall second (0 = as fast as possible; default: the live block's)")
      ->check(CLI::Range(0.0, 1000.0));
  c->add_option("--foxglove", options->foxglove_port,
                "serve the flight to Foxglove (its WebSocket protocol) on this port while flying (0: any free port)")
      ->check(CLI::Range(0, 65535));
  c->add_option("--web-bind", options->web_bind, "address the web view listens on")->capture_default_str();
  return [options, no_plots] {
    options->plots = !*no_plots;
    return run_live(*options);
  };
}

[[maybe_unused]] const bool kLiveRegistered = register_command({80, "live", add_live});

}  // namespace

}  // namespace updraft::cli
