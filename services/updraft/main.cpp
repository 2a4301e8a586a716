// updraft: the user's command. Subcommands:
//   run [EXPERIMENT] [--workers N] [--out DIR]     the sweep as DDS processes on this machine
//   sweep --in-process [EXPERIMENT] [--out DIR]   the sweep in this process
//   report DIR                                     redraw the plots of an output folder
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>

#include "dds/catalogue.h"
#include "dds/participant.h"
#include "dds/profile_gen.h"
#include "dds/security.h"
#include "dds/service.h"
#include "detection/detectors.h"
#include "experiment/config.h"
#include "experiment/output.h"
#include "experiment/sweep.h"
#include "util/error.h"
#include "echo.h"
#include "launch.h"
#include "compare.h"
#include "study.h"
#include "simulate.h"
#include "flight.h"
#include "live.h"
#include "web.h"
#include "record.h"
#include "bridge.h"
#include "benchmark.h"
#include "util/progress.h"

namespace {

std::atomic<bool> g_stop{false};  // the one global: signal -> stop() bridge

extern "C" void on_signal(int) { g_stop.store(true); }

constexpr const char* kDefaultExperiment = "deploy/experiments/paper.textproto";

std::string default_out_dir(const updraft::experiment::ExperimentSpec& spec) { return "out/" + spec.name(); }

int sweep_in_process(const std::string& experiment_path, std::string out_dir, bool plots, unsigned lanes) {
  using namespace updraft::experiment;
  const auto spec = load_experiment(experiment_path);
  if (out_dir.empty()) out_dir = default_out_dir(spec);
  const auto isa = updraft::learning::default_isa();
  spdlog::info("sweep {}: {} alphas x {} runs, in process, {} runs at a time in lock-step ({} kernel)", spec.name(),
               spec.alpha_deg.size(), spec.runs(), lanes, updraft::learning::isa_name(isa));
  updraft::ProgressBar bar("sweep " + spec.name());
  const auto t0 = std::chrono::steady_clock::now();
  SweepOutputs outputs;
  const bool complete = run_all_in_process(
      spec, outputs, [&](std::size_t done, std::size_t total) { bar.update(done, total); }, g_stop, {lanes, isa});
  bar.finish();
  if (!complete) {
    spdlog::warn("interrupted: nothing written to {}", out_dir);
    return 130;
  }
  const double sweep_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto outcome = finish_sweep(spec, outputs);
  OutputOptions options;
  options.plots = plots;
  write_output_folder(spec, outcome, out_dir, options);
  spdlog::info("sweep {} done in {:.1f} s ({:.1f} runs/s); results in {}", spec.name(), sweep_s,
               static_cast<double>(spec.total_runs()) / sweep_s, out_dir);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("updraft");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^%l%$ %v");

  CLI::App app{"updraft: thermal detection by a tanh neuron, after Stankunas & Suzdalev (2011)"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));

  auto* sweep = app.add_subcommand("sweep", "run the paper's sweep and write its output folder");
  std::string experiment = kDefaultExperiment;
  std::string out_dir;
  bool in_process = false;
  bool no_plots = false;
  sweep->add_option("experiment", experiment, "experiment file (Protobuf text format)")->capture_default_str();
  sweep->add_option("--out", out_dir, "output folder (default out/<experiment name>)");
  sweep->add_flag("--in-process", in_process, "run every train/evaluate run in this process");
  sweep->add_flag("--no-plots", no_plots, "skip the PNG plots");
  unsigned sweep_lanes = updraft::experiment::kDefaultLanes;
  sweep->add_option("--lanes", sweep_lanes, "runs trained together in lock-step (same results for any count)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 4096u));

  auto* run = app.add_subcommand("run", "run the sweep as separate DDS processes on this machine");
  updraft::cli::RunOptions run_options;
  run_options.experiments = {kDefaultExperiment};
  bool run_no_plots = false;
  run->add_option("experiment", run_options.experiments,
                  "experiment file (Protobuf text format); several are swept together, sharded as one sweep, each "
                  "into <out>/<file stem>")
      ->capture_default_str();
  run->add_option("--workers", run_options.workers, "worker processes kept alive")->capture_default_str()->check(CLI::Range(1u, 256u));
  run->add_option("--gliders", run_options.gliders, "glider processes")->capture_default_str()->check(CLI::Range(1u, 64u));
  run->add_option("--atmospheres", run_options.atmospheres, "atmosphere processes")->capture_default_str()->check(CLI::Range(1u, 64u));
  run->add_option("--lanes", run_options.lanes, "runs each worker trains together")->capture_default_str()->check(CLI::Range(1u, 4096u));
  run->add_option("--chunk", run_options.chunk, "runs per work order (default: the farm's)")->check(CLI::Range(1u, 65536u));
  unsigned max_restarts = run_options.restarts.max_restarts_per_minute;
  run->add_option("--max-restarts", max_restarts, "restarts of one child per minute before giving up")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1000u));
  run->add_option("--out", run_options.out_dir, "output folder (default out/<first experiment's name>)");
  run->add_option("--domain", run_options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  run->add_option("--qos", run_options.qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");
  run->add_flag("--no-plots", run_no_plots, "skip the PNG plots");
  run->add_flag("--data-sharing,!--no-data-sharing", run_options.data_sharing,
                "air and flight-state batches through shared memory (Fast DDS data-sharing) rather than UDP (never "
                "under --secure; a child killed mid-sweep may take a peer down with it, which is then restarted)");
  run->add_flag("--keep-logs", run_options.keep_logs, "keep <out>.logs after a clean sweep too (CPU and phases per process)");
  run->add_option("--secure", run_options.security,
                  "run every process under DDS-Security with the PKI in this folder (default <out>.pki, made if "
                  "missing)")
      ->expected(0, 1);

  auto* pki = app.add_subcommand("pki", "certificates and signed permissions for DDS-Security");
  pki->require_subcommand(1);
  updraft::dds::PkiOptions pki_options;
  std::string pki_dir, pki_role, pki_host;
  auto* pki_init = pki->add_subcommand("init", "make the identity CA, the permissions CA, governance, and an identity "
                                               "with permissions for every role on every host");
  pki_init->add_option("folder", pki_dir, "new PKI folder")->required();
  pki_init->add_option("--hosts", pki_options.hosts, "host names (default: this machine's)")->delimiter(',');
  pki_init->add_option("--days", pki_options.days, "validity of the identities and permissions")
      ->capture_default_str()
      ->check(CLI::Range(1, 36500));
  auto* pki_issue = pki->add_subcommand("issue", "issue one more identity and its permissions with a folder's CAs");
  pki_issue->add_option("folder", pki_dir, "PKI folder")->required()->check(CLI::ExistingDirectory);
  pki_issue->add_option("--role", pki_role, "farm, atmosphere, glider, worker, detector or subscriber")->required();
  pki_issue->add_option("--host", pki_host, "host name (default: this machine's)");
  pki_issue->add_option("--days", pki_options.days, "validity")->capture_default_str()->check(CLI::Range(1, 36500));
  pki_issue->add_option("--backdate-days", pki_options.backdate_days, "validity starts this many days ago")
      ->check(CLI::Range(0, 36500));
  auto* pki_check = pki->add_subcommand("check", "check one role's files as a process would, before Fast DDS does");
  pki_check->add_option("folder", pki_dir, "PKI folder")->required()->check(CLI::ExistingDirectory);
  pki_check->add_option("--role", pki_role, "the role")->required();
  pki_check->add_option("--host", pki_host, "host name (default: this machine's)");

  auto* echo = app.add_subcommand("echo", "print every sample of one of updraft's topics as a JSON line");
  updraft::cli::EchoOptions echo_options;
  echo->add_option("topic", echo_options.topic, "one of: " + updraft::cli::echo_topics())->required();
  echo->add_option("--domain", echo_options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  echo->add_option("--qos", echo_options.qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");
  echo->add_option("--count", echo_options.count, "stop after this many samples");
  echo->add_flag("--times", echo_options.times,
                 "each line as {sample, source_time_ns, reception_time_ns}: when it was written and when it arrived");
  echo->add_flag("--writer", echo_options.writer,
                 "each line as {sample, writer, sequence}: the writer's GUID and the sample's sequence number there");
  echo->add_flag("--ros-naming", echo_options.ros_naming, "the topic under ROS 2 names (rt/ prefix, dds_ type)");
  echo->add_option("--security", echo_options.security, "PKI folder: read as the subscriber role, under DDS-Security");

  auto* record = app.add_subcommand("record", "record updraft's topics of a DDS domain into an MCAP file until Ctrl-C");
  updraft::cli::RecordOptions record_options;
  record->add_option("file", record_options.file, "MCAP file to write")->required();
  record->add_option("--topics", record_options.topics, "topics to record (default: all but the sweep's routed ones): " +
                                                             updraft::dds::catalogue_names(false))
      ->delimiter(',');
  record->add_option("--domain", record_options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  record->add_option("--qos", record_options.qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");
  record->add_option("--security", record_options.security, "PKI folder: read as the subscriber role, under DDS-Security");
  record->add_option("--chunk-s", record_options.chunk_s, "a chunk reaches the file at least this often (s)")
      ->capture_default_str();

  auto* play = app.add_subcommand("play", "publish an MCAP recording over DDS again, with its original timing");
  updraft::cli::PlayOptions play_options;
  play->add_option("file", play_options.file, "MCAP file (updraft record, or any with updraft's topics as cdr)")
      ->required()
      ->check(CLI::ExistingFile);
  play->add_option("--topics", play_options.topics, "topics to play (default: all of the file's updraft topics)")
      ->delimiter(',');
  play->add_option("--speed", play_options.speed, "recorded seconds per wall second (0 = as fast as possible)")
      ->capture_default_str();
  play->add_option("--wait-readers", play_options.wait_readers,
                   "before the first sample, wait up to 30 s for this many readers of each topic")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  play->add_option("--domain", play_options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  play->add_option("--qos", play_options.qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");

  auto* bridge = app.add_subcommand("bridge", "serve what a DDS domain carries to Foxglove (its WebSocket protocol)");
  updraft::cli::BridgeOptions bridge_options;
  std::vector<double> bridge_origin;
  bridge->add_option("--foxglove", bridge_options.port, "port of the Foxglove WebSocket server (0: any free port)")
      ->required()
      ->check(CLI::Range(0, 65535));
  bridge->add_option("--bind", bridge_options.bind, "address to listen on (localhost unless told otherwise)")
      ->capture_default_str();
  bridge->add_option("--topics", bridge_options.topics, "topics to serve (default: all but the sweep's routed ones): " +
                                                             updraft::dds::catalogue_names(false))
      ->delimiter(',');
  bridge->add_option("--origin", bridge_origin,
                     "LAT,LON in degrees: where x = y = 0 of the flight states is, for the map (default: the Olsztyn flight's start)")
      ->delimiter(',')
      ->expected(2);
  bridge->add_option("--client-backlog-bytes", bridge_options.max_client_backlog_bytes,
                     "drop a client with more than this waiting to be sent to it")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{4096}, std::size_t{1} << 32));
  bridge->add_option("--domain", bridge_options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  bridge->add_option("--qos", bridge_options.qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");
  bridge->add_option("--security", bridge_options.security, "PKI folder: read as the subscriber role, under DDS-Security");

  auto* live = app.add_subcommand("live", "fly gliders through a thermal field and score live detections");
  updraft::cli::LiveOptions live_options;
  live_options.experiment = std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/quick.textproto";
  bool live_no_plots = false;
  live->add_option("experiment", live_options.experiment, "experiment file (its live { } block)")->capture_default_str();
  live->add_option("--model", live_options.model, "model checkpoint for learned, neuron and mlp (default: train one first: deploy/experiments/learned.textproto, or the quick preset)");
  live->add_option("--gliders", live_options.gliders, "gliders flying at once (one fleet process)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 100000u));
  live->add_option("--out", live_options.out_dir, "output folder (default out/<experiment name>-live)");
  live->add_option("--domain", live_options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  live->add_option("--qos", live_options.qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");
  live->add_option("--secure", live_options.security,
                   "every process under DDS-Security with the PKI in this folder (updraft pki init)")
      ->check(CLI::ExistingDirectory);
  live->add_flag("--ros-naming", live_options.ros_naming, "publish detections under ROS 2 names");
  live->add_option("--wait-subscribers", live_options.wait_subscribers,
                   "fly only once this many readers of the detections topic (other programs') are discovered")
      ->capture_default_str();
  live->add_option("--method", live_options.method, "the detector's method: netto, ekf, locator, learned, neuron or mlp")
      ->capture_default_str()
      ->check(CLI::IsMember(updraft::detection::method_names()));
  live->add_option("--polar", live_options.polar,
                   "speed polar for netto, ekf and locator: three AIRSPEED_KMH:SINK_M_S points (default: fitted to the aircraft)");
  live->add_flag("--no-plots", live_no_plots, "skip the flight plot");
  live->add_option("--web", live_options.web_port, "serve the live web view on this port while flying")
      ->check(CLI::Range(1, 65535));
  live->add_option("--real-time-factor", live_options.real_time_factor,
                   "simulated seconds per wall second (0 = as fast as possible; default: the live block's)")
      ->check(CLI::Range(0.0, 1000.0));
  live->add_option("--foxglove", live_options.foxglove_port,
                   "serve the flight to Foxglove (its WebSocket protocol) on this port while flying (0: any free port)")
      ->check(CLI::Range(0, 65535));
  live->add_option("--web-bind", live_options.web_bind, "address the web view listens on")->capture_default_str();

  auto* web = app.add_subcommand("web", "serve a live web view of what a DDS domain carries (gliders, thermals, sweeps)");
  updraft::cli::WebOptions web_options;
  web->add_option("--port", web_options.port, "port")->capture_default_str()->check(CLI::Range(1, 65535));
  web->add_option("--bind", web_options.bind, "address to listen on (localhost unless told otherwise)")->capture_default_str();
  web->add_option("--domain", web_options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  web->add_option("--qos", web_options.qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");
  web->add_flag("--ros-naming", web_options.ros_naming, "read detections under ROS 2 names");

  auto* profile = app.add_subcommand("dds-profile", "write a Fast DDS profiles file for unicast discovery of a host list");
  updraft::dds::UnicastProfileOptions profile_options;
  std::string profile_base = updraft::dds::resolve_profiles_file("");
  std::string profile_out;
  profile->add_option("--peers", profile_options.peers, "hosts (names or IPv4 addresses), comma-separated")
      ->required()
      ->delimiter(',');
  profile->add_option("--participants-per-host", profile_options.participants_per_host,
                      "participant ids probed per host: more than the processes any host runs")
      ->capture_default_str();
  profile->add_option("--base", profile_base, "profiles file to start from")->capture_default_str()->check(CLI::ExistingFile);
  profile->add_option("--out", profile_out, "write here (default: standard output)");

  auto* flight = app.add_subcommand("flight", "run every detector on a real flight log (IGC) and score them against the pilot's climbs");
  updraft::cli::FlightOptions flight_options;
  bool flight_no_plots = false;
  flight->add_option("igc", flight_options.igc, "IGC flight log, or a folder of them (with their truth files, if simulated)")
      ->required()
      ->check(CLI::ExistingPath);
  flight->add_option("--model", flight_options.model, "neuron checkpoint (default: train one on the quick preset first)")
      ->check(CLI::ExistingFile);
  flight->add_option("--learned-model", flight_options.learned_model,
                     "the learned detector's checkpoint (default: train one, deploy/experiments/learned.textproto)")
      ->check(CLI::ExistingFile);
  flight->add_option("--polar", flight_options.polar,
                     "the glider's speed polar, three AIRSPEED_KMH:SINK_M_S points (default: estimated from the log's "
                     "straight glides, drawn toward its class's polar)");
  flight->add_option("--out", flight_options.out_dir, "output folder (default out/flight-<log name>)");
  flight->add_flag("--no-plots", flight_no_plots, "skip the flight plot");

  auto* replay = app.add_subcommand("replay", "publish a flight log (IGC) as live flight states, with its own timestamps");
  updraft::cli::ReplayOptions replay_options;
  replay->add_option("igc", replay_options.igc, "IGC flight log")->required()->check(CLI::ExistingFile);
  replay->add_option("--speed", replay_options.speed, "log seconds per wall second (0 = as fast as possible)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100000.0));
  replay->add_option("--aircraft-id", replay_options.aircraft_id, "aircraft id (default: the log's competition id)");
  replay->add_option("--domain", replay_options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  replay->add_option("--qos", replay_options.qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");
  replay->add_option("--mcap", replay_options.mcap,
                     "also write the replayed flight states, and the fixes as foxglove.LocationFix, into this MCAP file");
  replay->add_option("--security", replay_options.security, "PKI folder: publish as the glider role, under DDS-Security");

  auto* compare = app.add_subcommand("compare", "every detector on the same simulated flights (noise, gusts, closed loop), one table");
  updraft::cli::CompareCliOptions compare_options;
  for (const char* s : {"sitl-1", "sitl-2", "sitl-3", "scenario-allen"})
    compare_options.experiments.push_back(std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/" + s + ".textproto");
  // ArduPilot's noises, then more process noise, more measurement noise, a vaguer first guess.
  compare_options.ekf_q = {"0.001:0.03", "0.001:1", "0.01:0.03", "0.001:0.03:0.8", "0.001:0.03:0.45:2500",
                           "0.001:0.03:0.8:2500", "0.001:1:0.8:2500"};
  bool compare_no_plots = false;
  compare->add_option("experiment", compare_options.experiments, "scenario files (their live { } blocks), each a section")
      ->capture_default_str();
  compare->add_option("--model", compare_options.model, "neuron checkpoint (default: train one on each scenario first)")
      ->check(CLI::ExistingFile);
  compare->add_option("--learned-model", compare_options.learned_model,
                      "the learned detector's checkpoint (default: train one, deploy/experiments/learned.textproto)")
      ->check(CLI::ExistingFile);
  compare->add_option("--ekf-q", compare_options.ekf_q,
                      "the EKF's noises to try as well, each Q_STRENGTH_SD:Q_OTHER_SD[:R_M_S[:FIRST_GUESS_VAR_M2]] (\"\" for none)")
      ->capture_default_str();
  compare->add_option("--gliders", compare_options.gliders, "gliders per method")->capture_default_str()->check(CLI::Range(1u, 1000u));
  compare->add_option("--out", compare_options.out_dir, "output folder (default out/<experiment name>-compare)");
  compare->add_flag("--no-plots", compare_no_plots, "skip the plot");

  auto* simulate = app.add_subcommand("simulate", "simulated flights through a scenario's thermals, as IGC logs with their truth");
  updraft::cli::SimulateOptions simulate_options;
  simulate_options.scenario = std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/scenario-xc.textproto";
  simulate->add_option("scenario", simulate_options.scenario, "experiment file (its live { } block)")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  simulate->add_option("--igc", simulate_options.igc_dir, "write the logs (and their truth) into this folder")->required();
  simulate->add_option("--gliders", simulate_options.gliders, "flights")->capture_default_str()->check(CLI::Range(1u, 10000u));
  simulate->add_option("--types", simulate_options.types,
                       "glider types, in turn (discus-2b, ask-21, ka-8, ls-8-18m, paraglider, hang-glider, uav; default the sailplanes)")
      ->delimiter(',');
  simulate->add_option("--intervals", simulate_options.intervals_s, "seconds between fixes (each a log of its own)")
      ->delimiter(',')
      ->capture_default_str();
  simulate->add_option("--tas", simulate_options.tas, "the LX TAS/VAT extensions: with, without, both")
      ->capture_default_str()
      ->check(CLI::IsMember({"with", "without", "both"}));

  updraft::cli::BenchmarkOptions benchmark_options;
  auto* benchmark = updraft::cli::add_benchmark_command(app, benchmark_options);

  auto* study = app.add_subcommand("study", "sweep every variant of a study and compare their zones of uncertainty");
  updraft::cli::StudyOptions study_options;
  study_options.study = std::string(UPDRAFT_SOURCE_DIR) + "/deploy/studies/paper-zone.textproto";
  bool study_no_plots = false;
  study->add_option("study", study_options.study, "study file (schema: Study in idl/experiment.proto)")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  study->add_option("--out", study_options.out_dir, "output folder (default out/<study name>)");
  study->add_flag("--no-plots", study_no_plots, "skip the plots");
  study->add_option("--workers", study_options.workers,
                    "sweep each variant over DDS through the farm with this many workers (default: in process)")
      ->check(CLI::Range(1u, 256u));
  study->add_option("--domain", study_options.domain, "DDS domain id for --workers (default: $UPDRAFT_DOMAIN_ID, else 0)");

  auto* report = app.add_subcommand("report", "redraw the plots of an output folder");
  std::string report_dir;
  report->add_option("folder", report_dir, "output folder of a sweep")->required()->check(CLI::ExistingDirectory);

  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::from_str(log_level));
  try {
    if (*echo) return updraft::cli::echo(echo_options);
    if (*web) return updraft::cli::run_web(web_options);
    if (*record) return updraft::cli::run_record(record_options);
    if (*play) return updraft::cli::run_play(play_options);
    if (*bridge) {
      if (!bridge_origin.empty()) {
        if (!(bridge_origin[0] >= -89 && bridge_origin[0] <= 89 && bridge_origin[1] >= -180 && bridge_origin[1] <= 180)) {
          throw updraft::InputError(fmt::format("bridge: --origin {},{} is out of range (latitude [-89, 89], longitude "
                                                "[-180, 180] degrees; a flat earth needs a latitude short of the poles)",
                                                bridge_origin[0], bridge_origin[1]));
        }
        bridge_options.origin.latitude_deg = bridge_origin[0];
        bridge_options.origin.longitude_deg = bridge_origin[1];
      }
      return updraft::cli::run_bridge(bridge_options);
    }
    if (*flight) {
      flight_options.plots = !flight_no_plots;
      return updraft::cli::run_flight(flight_options);
    }
    if (*replay) return updraft::cli::run_replay(replay_options);
    if (*simulate) return updraft::cli::run_simulate(simulate_options);
    if (*benchmark) return updraft::cli::run_benchmark(benchmark_options);
    if (*study) {
      study_options.plots = !study_no_plots;
      return updraft::cli::run_study(study_options);
    }
    if (*compare) {
      compare_options.plots = !compare_no_plots;
      return updraft::cli::run_compare(compare_options);
    }
    if (*live) {
      live_options.plots = !live_no_plots;
      return updraft::cli::run_live(live_options);
    }
    if (*pki_init) {
      updraft::dds::pki_init(pki_dir, pki_options);
      spdlog::info("PKI in {}: keep {}/ca private; a host needs the top-level files and its own hosts/<host>/", pki_dir,
                   pki_dir);
      return 0;
    }
    if (*pki_issue) {
      updraft::dds::pki_issue(pki_dir, pki_role, pki_host, pki_options);
      spdlog::info("issued {} on {} in {}", pki_role, pki_host.empty() ? "this host" : pki_host, pki_dir);
      return 0;
    }
    if (*pki_check) {
      const auto files = updraft::dds::security_files(pki_dir, pki_role, pki_host);
      updraft::dds::check_security_files(files);
      std::printf("%s: good for role %s\n", files.identity_certificate.c_str(), pki_role.c_str());
      return 0;
    }
    if (*run) {
      if (run->count("--secure") > 0 && run_options.security.empty()) {
        const auto first = updraft::experiment::load_experiment(run_options.experiments.front());
        run_options.security = (run_options.out_dir.empty() ? default_out_dir(first) : run_options.out_dir) + ".pki";
      }
      run_options.plots = !run_no_plots;
      run_options.restarts.max_restarts_per_minute = max_restarts;
      updraft::dds::exit_fast(updraft::cli::run_distributed(run_options));  // its children are gone by then
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    if (*sweep) {
      if (!in_process) {
        spdlog::error("sweep: add --in-process, or use `updraft run` for the distributed sweep");
        return 2;
      }
      return sweep_in_process(experiment, out_dir, !no_plots, sweep_lanes);
    }
    if (*profile) {
      const std::string xml = updraft::dds::unicast_profiles(profile_base, profile_options);
      if (profile_out.empty()) {
        std::fputs(xml.c_str(), stdout);
      } else {
        std::ofstream out(profile_out);
        if (!(out << xml)) throw updraft::InputError(profile_out + ": cannot write");
      }
      return 0;
    }
    if (*report) {
      updraft::experiment::draw_plots(report_dir, {});
      spdlog::info("plots redrawn in {}", report_dir);
      return 0;
    }
  } catch (const updraft::InputError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  return 0;
}
