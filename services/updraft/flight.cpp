#include "flight.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <memory>

#include "dds/pubsub.h"
#include "dds/recording.h"
#include "dds/security.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "experiment/detector_settings.h"
#include "experiment/output.h"
#include "simulation/simulated_log.h"
#include "flightlog/evaluate.h"
#include "foxglove/scene.h"
#include "report/flight_report.h"
#include "report/tables.h"
#include "launch.h"
#include "util/error.h"
#include "util/subprocess.h"

namespace updraft::cli {
namespace fs = std::filesystem;

namespace {

/// One log read and evaluated with `polar` where one is given, else with what the log's own
/// glides give (or its class's polar); with its truth where a truth file lies beside it.
report::FlightResult evaluate_log(const std::string& path, const std::optional<detection::SinkPolar>& polar,
                                  const std::vector<detection::DetectorOptions>& detectors) {
  report::FlightResult r;
  r.flight = flightlog::read_igc(path);
  auto reading = flightlog::read_flight(r.flight);
  const std::string class_name = detection::aircraft_class_name(reading.aircraft.aircraft_class);
  const std::string source =
      polar ? "given by --polar"
      : reading.polar.estimated
          ? fmt::format("estimated from the log's own glides, the {} class's polar lending it its shape", class_name)
          : fmt::format("the {} class's typical polar ({})", class_name, reading.polar.note);
  const auto used = polar ? *polar : reading.polar.polar;
  r.evaluation = flightlog::evaluate_flight(std::move(reading), used, source, detectors);
  const std::string truth = simulation::truth_path_of(path);
  if (fs::is_regular_file(truth)) report::score_with_truth(r, simulation::read_truth(truth));
  return r;
}

void log_result(const std::string& path, const report::FlightResult& r) {
  const auto& e = r.evaluation;
  spdlog::info("{}: {} fixes, {} circling climbs{}", path, r.flight.fixes.size(), e.climbs.size(),
               r.truth ? fmt::format(" ({} of the {} the glider circled in)", r.climbs.found, r.climbs.circled) : "");
  spdlog::info("  read as a {} ({}); height from the {} altitude; polar {}",
               detection::aircraft_class_name(e.reading.aircraft.aircraft_class),
               e.reading.aircraft.from_header ? "its header says so" : "from its speeds",
               flightlog::altitude_source_name(e.reading.altitude), e.polar_source);
  for (std::size_t i = 0; i < e.methods.size(); ++i) {
    const auto& m = e.methods[i];
    spdlog::info("  {:8} called {} of {} climbs, median lead {:+.0f} s, {:.1f} rising starts/h in sinking glide{}", m.method,
                 m.score.called, e.climbs.size(), m.score.median_lead_s, m.score.rising_in_sink_per_hour,
                 r.truth ? fmt::format("; truth: {} of {} encounters missed, {:.1f} false alarms/h", r.truth_scores[i].missed,
                                       r.truth_scores[i].encounters.size(), r.truth_scores[i].false_alarms_per_hour)
                         : "");
  }
}

}  // namespace

int run_flight(const FlightOptions& options) {
  std::optional<detection::SinkPolar> polar;
  if (!options.polar.empty()) polar = detection::SinkPolar::parse(options.polar, "--polar");
  std::optional<experiment::DetectorSettingsFile> settings;
  if (!options.settings.empty()) settings = experiment::load_detector_settings(options.settings);
  const bool folder = fs::is_directory(options.igc);
  const std::string dir = options.out_dir.empty() ? "out/flight-" + fs::path(options.igc).filename().stem().string()
                                                  : options.out_dir;
  std::vector<detection::DetectorOptions> detectors;
  for (const auto m : {detection::Method::kNetto, detection::Method::kEkf, detection::Method::kLocator,
                       detection::Method::kNeuron, detection::Method::kLearned}) {
    detection::DetectorOptions o;
    o.method = m;
    o.confirm_s = options.confirm_s;
    detectors.push_back(o);
  }
  detectors[3].model =
      learning::load_checkpoint(options.model.empty() ? experiment::train_shipped_model("quick", dir) : options.model);
  detectors[4].model = learning::load_checkpoint(options.learned_model.empty() ? experiment::train_shipped_model("learned", dir)
                                                                               : options.learned_model);
  if (settings) {
    std::string unused;
    for (const auto& entry : settings->methods)
      if (std::none_of(detectors.begin(), detectors.end(), [&](const auto& d) { return d.method == entry.first; }))
        unused += (unused.empty() ? "" : ", ") + entry.second.method();
    if (!unused.empty()) spdlog::warn("{}: settings for {}, which this command does not run, left out", settings->path, unused);
    for (auto& d : detectors)
      if (experiment::apply_settings(*settings, d))
        spdlog::info("{}: {} ({})", detection::method_name(d.method),
                     experiment::settings_of(d, "").ShortDebugString(), settings->path);
  }
  fs::create_directories(dir);
  if (!folder) {
    const auto r = evaluate_log(options.igc, polar, detectors);
    report::write_flight_report(r, dir);
    log_result(options.igc, r);
    if (options.plots) report::plot("plot_flight.py", {dir}, dir);
    spdlog::info("report in {}/report.md", dir);
    return 0;
  }
  // A folder: every log in it, each into its own sub-folder, and one summary.
  std::vector<std::string> logs;
  for (const auto& entry : fs::directory_iterator(options.igc))
    if (entry.is_regular_file() && entry.path().extension() == ".igc") logs.push_back(entry.path().string());
  std::sort(logs.begin(), logs.end());
  if (logs.empty()) throw InputError(fmt::format("{}: no .igc files in the folder", options.igc));
  std::vector<report::FlightResult> results;
  for (const auto& path : logs) {
    results.push_back(evaluate_log(path, polar, detectors));
    const std::string sub = (fs::path(dir) / fs::path(path).stem()).string();
    fs::create_directories(sub);
    report::write_flight_report(results.back(), sub);
    log_result(path, results.back());
  }
  report::write_flights_summary(results, dir);
  spdlog::info("{} logs; summary in {}/flights.md", results.size(), dir);
  return 0;
}

int run_replay(const ReplayOptions& options) {
  dds::StopSignal stop;
  const auto security = dds::security_for(options.security, "glider");
  const auto flight = flightlog::read_igc(options.igc);
  const auto track = flightlog::read_flight(flight).track;
  std::string id = options.aircraft_id;
  if (id.empty()) id = flight.competition_id.empty() ? fs::path(options.igc).stem().string() : flight.competition_id;
  for (const auto& n : track.notes) spdlog::info("{}: {}", options.igc, n);
  dds::Participant participant(dds::resolve_domain_id(options.domain), dds::resolve_profiles_file(options.qos),
                               "updraft-replay", security ? &*security : nullptr);
  dds::Writer<msg::LiveFlightState> writer(participant);
  std::unique_ptr<dds::Recording> recording;
  std::uint16_t states_channel = 0, fixes_channel = 0;
  // The flat earth's origin: read_flight's, the first fix.
  const foxglove::GeoOrigin origin{flight.fixes.front().latitude_deg, flight.fixes.front().longitude_deg, 0.0};
  if (!options.mcap.empty()) {
    recording = std::make_unique<dds::Recording>(options.mcap);
    states_channel = recording->channel(dds::catalogue_topic(dds::Topic<msg::LiveFlightState>::kName));
    fixes_channel = recording->json_channel("/updraft/location", foxglove::kLocationFixSchemaName,
                                            foxglove::location_fix_schema());
  }
  // Late subscribers get recent history from the live QoS; waiting a little for the first
  // lets a detector started at the same time see the flight from its start.
  const bool subscribed = writer.wait_for_readers(1, std::chrono::seconds(5));
  if (!subscribed) spdlog::info("no subscriber yet; replaying anyway");
  const auto start = std::chrono::steady_clock::now();
  std::size_t written = 0;
  for (std::size_t i = 0; i < track.observations.size() && !stop.stop_requested(); ++i) {
    const auto& o = track.observations[i];
    if (options.speed > 0) {
      const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(o.t_s / options.speed));
      const auto wait = due - std::chrono::steady_clock::now();
      if (wait > std::chrono::steady_clock::duration::zero() &&
          stop.wait_for(std::chrono::duration_cast<std::chrono::milliseconds>(wait)))
        break;
    }
    const auto s = dds::live_state(id, static_cast<std::uint64_t>(track.utc_us[i]), o.x_m, o.y_m, o.z_m, o.m);
    eprosima::fastrtps::Time_t when;
    when.seconds = static_cast<std::int32_t>(track.utc_us[i] / 1000000);
    when.nanosec = static_cast<std::uint32_t>(track.utc_us[i] % 1000000) * 1000u;
    if (writer.write(s, when)) ++written;
    // Matched on our side is not yet on the reader's: until it has matched us too, what we
    // send is lost to it. Its acknowledgment of the first state says it has.
    if (i == 0 && subscribed && !writer.wait_for_acknowledgments(std::chrono::seconds(5)))
      spdlog::info("the first flight state is not acknowledged after 5 s; replaying anyway");
    if (recording) {
      const auto at_ns = static_cast<std::uint64_t>(track.utc_us[i]) * 1000u;
      recording->write(states_channel, dds::encode_cdr(s), at_ns, at_ns);
      if (const auto fix = foxglove::location_fix(origin, id, o.x_m, o.y_m, o.z_m, at_ns)) {
        recording->write(fixes_channel, *fix, at_ns, at_ns);
      }
    }
  }
  if (recording) {
    recording->close();
    spdlog::info("wrote {} messages into {} ({} bytes)", recording->statistics().message_count, options.mcap,
                 recording->bytes_written());
  }
  spdlog::info("replayed {} of {} flight states of {} as aircraft {}", written, track.observations.size(), options.igc, id);
  return stop.stop_requested() ? 130 : 0;
}

namespace {

CommandRun add_flight(CLI::App& app) {
  auto options = std::make_shared<FlightOptions>();
  auto no_plots = std::make_shared<bool>(false);
  auto* c = app.add_subcommand("flight", "run every detector on a real flight log (IGC) and score them against the pilot's climbs");
  c->add_option("igc", options->igc, "IGC flight log, or a folder of them (with their truth files, if simulated)")
      ->required()
      ->check(CLI::ExistingPath);
  c->add_option("--model", options->model, "neuron checkpoint (default: train one on the quick preset first)")
      ->check(CLI::ExistingFile);
  c->add_option("--learned-model", options->learned_model,
                "the learned detector's checkpoint (default: train one, deploy/experiments/learned.textproto)")
      ->check(CLI::ExistingFile);
  c->add_option("--polar", options->polar,
                "the glider's speed polar, three AIRSPEED_KMH:SINK_M_S points (default: estimated from the log's straight "
                "glides, drawn toward its class's polar)");
  c->add_option("--out", options->out_dir, "output folder (default out/flight-<log name>)");
  auto* confirm = c->add_option("--confirm-s", options->confirm_s,
                                "seconds each method must say \"rising\" without a break before it is called (0: at once)")
                      ->capture_default_str()
                      ->check(CLI::Range(0.0, 600.0));
  auto* settings = c->add_option("--settings", options->settings,
                                 "each method's settings from a file (`updraft benchmark` writes settings-simulated.textproto, "
                                 "settings-real.textproto and settings-real-target.textproto; schema DetectorSettings in idl/experiment.proto)")
                       ->check(CLI::ExistingFile);
  settings->excludes(confirm);
  c->add_flag("--no-plots", *no_plots, "skip the flight plot");
  return [options, no_plots] {
    options->plots = !*no_plots;
    return run_flight(*options);
  };
}

CommandRun add_replay(CLI::App& app) {
  auto options = std::make_shared<ReplayOptions>();
  auto* c = app.add_subcommand("replay", "publish a flight log (IGC) as live flight states, with its own timestamps");
  c->add_option("igc", options->igc, "IGC flight log")->required()->check(CLI::ExistingFile);
  c->add_option("--speed", options->speed, "log seconds per wall second (0 = as fast as possible)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100000.0));
  c->add_option("--aircraft-id", options->aircraft_id, "aircraft id (default: the log's competition id)");
  add_dds_options(*c, options->domain, options->qos);
  c->add_option("--mcap", options->mcap,
                "also write the replayed flight states, and the fixes as foxglove.LocationFix, into this MCAP file");
  c->add_option("--security", options->security, "PKI folder: publish as the glider role, under DDS-Security");
  return [options] { return run_replay(*options); };
}

[[maybe_unused]] const bool kFlightRegistered = register_command({110, "flight", add_flight}) && register_command({120, "replay", add_replay});

}  // namespace

}  // namespace updraft::cli
