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
#include "experiment/scoring.h"
#include "experiment/sweep.h"
#include "learning/classifier.h"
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

std::string model_root(const std::string& out_dir) {
  const auto parent = fs::path(out_dir).parent_path();
  return parent.empty() ? "." : parent.string();
}

std::string train_default_model(const std::string& out_root) {
  return experiment::train_model(experiment::shipped_experiment("quick"), out_root);
}

std::string train_learned_model(const std::string& out_root) {
  return experiment::train_model(experiment::shipped_experiment("learned"), out_root);
}

namespace {

struct Track {
  std::vector<experiment::TruthSample> truth;
  std::vector<experiment::DetectionSample> detections;
  std::vector<double> outputs;  ///< per detection
};

}  // namespace

int run_live(const LiveOptions& options) {
  dds::StopSignal stop;
  const auto spec = experiment::load_experiment(options.experiment);
  const std::string out_dir = options.out_dir.empty() ? "out/" + spec.name() + "-live" : options.out_dir;
  // The methods that run a checkpoint get one (trained first when none is given); the glider
  // flies at the paper's network's angle of attack when it has one, else at its own default.
  const auto method = detection::method_from_name(options.method);
  std::string model_path = options.model;
  if (model_path.empty() && detection::method_needs_model(method))
    model_path = method == detection::Method::kLearned ? train_learned_model(model_root(out_dir))
                                                       : train_default_model(model_root(out_dir));
  std::optional<learning::Model> model;
  if (!model_path.empty()) model = learning::load_checkpoint(model_path);
  std::optional<double> alpha_deg;
  if (model && !model->detector) alpha_deg = model->provenance.alpha_deg;
  const int domain = dds::resolve_domain_id(options.domain);
  const std::string qos = dds::resolve_profiles_file(options.qos);
  const std::string bin = executable_dir();
  const std::string logs = out_dir + ".logs";
  fs::create_directories(logs);

  // Record the truth and the detections, as any other program on the domain could.
  const auto security = dds::security_for(options.security, "subscriber");
  dds::Participant participant(domain, qos, "updraft-live", security ? &*security : nullptr);
  std::mutex mutex;
  std::map<std::string, Track> tracks;
  DurationHistogram latency;  // flight state written -> its detection received here
  LastEvent last_detection;  // marked by the reader's thread, read by this one
  std::optional<dds::TopicNaming> naming;
  if (options.ros_naming) {
    naming = dds::ros_naming(dds::Topic<msg::ThermalDetection>::kName, msg::ThermalDetectionPubSubType().getName());
  }
  dds::DropLog drops;
  // The air's truth goes to each glider process's partition: read them all.
  dds::Reader<msg::LiveAirBatch> air(
      participant,
      [&](const msg::LiveAirBatch& a, const auto& info) {
        if (!drops.admit(dds::check(a), info, "live air")) return;
        std::lock_guard lock(mutex);
        for (std::size_t i = 0; i < a.aircraft_id().size() && i < a.vertical_m_s().size(); ++i) {
          tracks[a.aircraft_id()[i]].truth.push_back({static_cast<double>(a.time_us()) / 1e6, a.vertical_m_s()[i]});
        }
      },
      {"glider.*"});  // every fleet's partition (and what permissions grant)
  std::unique_ptr<WebServer> web;
  if (options.web_port > 0) {
    WebOptions w;
    w.port = options.web_port;
    w.bind = options.web_bind;
    w.ros_naming = options.ros_naming;
    web = std::make_unique<WebServer>(participant, w);
    spdlog::info("live: web view at {}", web->url());
  }
  std::unique_ptr<FoxgloveBridge> foxglove;
  if (options.foxglove_port) {
    BridgeOptions b;
    b.port = *options.foxglove_port;
    b.bind = options.web_bind;
    foxglove = std::make_unique<FoxgloveBridge>(participant, b);
    spdlog::info("live: Foxglove WebSocket at {}", foxglove->url());
  }
  dds::Reader<msg::ThermalDetection> detections(
      participant,
      [&](const msg::ThermalDetection& d, const auto& info) {
        if (!drops.admit(dds::check(d), info, "a detection")) return;
        std::lock_guard lock(mutex);
        // The detector stamps a detection with its newest input's source time (detections.idl).
        latency.add(dds::seconds_of(info.reception_timestamp) - dds::seconds_of(info.source_timestamp));
        auto& t = tracks[d.aircraft_id()];
        t.detections.push_back({static_cast<double>(d.measured_time_us()) / 1e6, static_cast<learning::Verdict>(d.verdict())});
        t.outputs.push_back(d.output());
        last_detection.mark();
      },
      {}, {}, dds::Topic<msg::ThermalDetection>::kProfile, naming);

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
  if (model) detector_args.insert(detector_args.end(), {"--model", model_path});
  if (!options.polar.empty()) detector_args.insert(detector_args.end(), {"--polar", options.polar});
  if (options.ros_naming) detector_args.push_back("--ros-naming");
  auto detector = start("detector", detector_args);
  if (!detections.wait_for_writers(1, 30s)) throw std::runtime_error("the detector did not come up; see " + logs);
  if (options.wait_subscribers > 0) {
    // Discovered, not yet matched with the detector's writer: that follows within
    // milliseconds, and its history (TRANSIENT_LOCAL, the last 1000 detections) covers it.
    const std::string topic = naming ? naming->topic : dds::Topic<msg::ThermalDetection>::kName;
    spdlog::info("live: waiting for {} subscriber(s) of {} before the flight", options.wait_subscribers, topic);
    auto logged = std::chrono::steady_clock::now();
    while (participant.remote_readers(topic) < static_cast<int>(options.wait_subscribers)) {
      if (stop.wait_for(50ms)) {
        for (auto* p : {atmosphere.get(), detector.get()}) p->stop(10s);
        return 130;
      }
      if (std::chrono::steady_clock::now() - logged > 10s) {
        logged = std::chrono::steady_clock::now();
        spdlog::info("live: {} of {} subscriber(s) of {} so far", participant.remote_readers(topic), options.wait_subscribers,
                     topic);
      }
    }
  }
  // All gliders in one fleet process (one sample per step each way, however many fly).
  std::vector<std::unique_ptr<Subprocess>> gliders;
  std::vector<std::string> glider_args{bin + "/updraft-glider", "--live", "--fleet", std::to_string(options.gliders),
                                       "--name", "gliders"};
  if (alpha_deg) glider_args.insert(glider_args.end(), {"--alpha-deg", fmt::format("{}", *alpha_deg)});
  if (options.real_time_factor) {
    glider_args.insert(glider_args.end(), {"--real-time-factor", fmt::format("{}", *options.real_time_factor)});
  }
  gliders.push_back(start("gliders", glider_args));
  spdlog::info("live: {} glider(s){}, method {}{}; logs in {}", options.gliders,
               alpha_deg ? fmt::format(" at alpha {} deg", *alpha_deg) : "", options.method,
               model ? ", model " + model->model_id : "", logs);
  int failed = 0;
  for (auto& g : gliders) {
    while (g->running()) {
      if (stop.wait_for(100ms)) g->signal(SIGTERM);
    }
    failed += *g->exit_code() != 0 ? 1 : 0;
  }
  // The last detections are on their way: wait until none came for a second (10 s at most).
  last_detection.wait_quiet(1s, 10s);
  for (auto* p : {atmosphere.get(), detector.get()}) p->signal(SIGTERM);
  for (auto* p : {atmosphere.get(), detector.get()}) p->stop(10s);
  if (stop.stop_requested()) return 130;
  if (failed) {
    spdlog::error("{} glider(s) failed; logs in {}", failed, logs);
    return 1;
  }

  // Score and write the folder.
  fs::create_directories(out_dir);
  nlohmann::json report;
  report["experiment"] = spec.name();
  report["method"] = options.method;
  report["model_id"] = model ? nlohmann::json(model->model_id) : nlohmann::json();
  report["alpha_deg"] = alpha_deg ? nlohmann::json(*alpha_deg) : nlohmann::json();
  report["core_threshold_m_s"] = spec.proto.live().core_threshold_m_s();
  report["gliders"] = options.gliders;
  std::lock_guard lock(mutex);
  report["latency_s"] = {{"detections", latency.count()},
                         {"p50", latency.quantile_s(0.5)},
                         {"p99", latency.quantile_s(0.99)},
                         {"max", latency.max_s()}};
  spdlog::info("live: {} detections; latency from flight state to detection p50 {:.1f} ms, p99 {:.1f} ms, worst {:.1f} ms",
               latency.count(), 1e3 * latency.quantile_s(0.5), 1e3 * latency.quantile_s(0.99), 1e3 * latency.max_s());
  std::size_t all_encounters = 0, all_missed = 0, all_false_alarms = 0;
  for (auto& [id, t] : tracks) {
    std::sort(t.truth.begin(), t.truth.end(), [](auto& a, auto& b) { return a.t_s < b.t_s; });
    const auto score = experiment::score_flight(t.truth, t.detections, {spec.proto.live().core_threshold_m_s()});
    nlohmann::json encounters = nlohmann::json::array();
    for (const auto& e : score.encounters) {
      encounters.push_back({{"enter_s", e.enter_s}, {"exit_s", e.exit_s}, {"detected", e.detected}, {"delay_s", e.delay_s}});
    }
    report["aircraft"][id] = {{"steps", t.truth.size()},
                              {"detections", t.detections.size()},
                              {"encounters", encounters},
                              {"missed_thermals", score.missed},
                              {"false_alarms", score.false_alarms},
                              {"flight_hours", score.flight_hours},
                              {"false_alarms_per_hour", score.false_alarms_per_hour},
                              {"mean_delay_s", score.mean_delay_s},
                              {"max_delay_s", score.max_delay_s}};
    std::ofstream csv(fs::path(out_dir) / fmt::format("flight_{}.csv", id));
    csv << "time_s,true_w_m_s,output,verdict\n";
    // One row per detection, beside the truth at its time.
    std::size_t j = 0;
    for (std::size_t k = 0; k < t.detections.size(); ++k) {
      const double ts = t.detections[k].t_s;
      while (j + 1 < t.truth.size() && t.truth[j + 1].t_s <= ts) ++j;
      csv << fmt::format("{},{},{},{}\n", ts, t.truth.empty() ? 0.0 : t.truth[j].vertical_m_s, t.outputs[k],
                         static_cast<int>(t.detections[k].verdict));
    }
    all_encounters += score.encounters.size();
    all_missed += score.missed;
    all_false_alarms += score.false_alarms;
    if (tracks.size() <= 16) {
      spdlog::info("{}: {} encounters, {} missed, {} false alarms ({:.1f} per hour), mean delay {:.1f} s", id,
                   score.encounters.size(), score.missed, score.false_alarms, score.false_alarms_per_hour,
                   score.mean_delay_s);
    }
  }
  if (tracks.size() > 16) {
    spdlog::info("{} aircraft: {} encounters, {} missed, {} false alarms (each aircraft in score.json)", tracks.size(),
                 all_encounters, all_missed, all_false_alarms);
  }
  std::ofstream(fs::path(out_dir) / "score.json") << report.dump(2) << "\n";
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

[[maybe_unused]] const bool kRegistered = register_command({80, "live", add_live});

}  // namespace

}  // namespace updraft::cli
