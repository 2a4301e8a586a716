#include "simulate.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "simulation/live.h"
#include "simulation/simulated_log.h"
#include "flightlog/igc_writer.h"
#include "report/tables.h"
#include "util/error.h"
#include "util/rng.h"

namespace updraft::cli {
namespace fs = std::filesystem;

int run_simulate(const SimulateOptions& options) {
  const auto spec = experiment::load_experiment(options.scenario);
  std::vector<simulation::GliderType> types;
  if (options.types.empty()) {
    types = simulation::sailplanes();
  } else {
    for (const auto& t : options.types) types.push_back(simulation::glider_type(t, spec));
  }
  std::vector<bool> tas_modes;
  if (options.tas == "with" || options.tas == "both") tas_modes.push_back(true);
  if (options.tas == "without" || options.tas == "both") tas_modes.push_back(false);
  if (tas_modes.empty()) throw InputError(fmt::format("--tas {}: allowed with, without, both", options.tas));
  for (unsigned i : options.intervals_s)
    if (i < 1 || i > 60) throw InputError(fmt::format("--intervals: {} s is out of range; allowed 1 ... 60 s", i));
  fs::create_directories(options.igc_dir);
  const auto field = simulation::make_thermal_field(spec);
  const auto& live = spec.proto.live();
  const simulation::TruthPilot pilot = simulation::scenario_pilot(spec);
  Rng starts(derive_seed(live.seed(), name_key("simulate starts")));
  report::MarkdownTable table({"log", "glider", "hours", "circling climbs", "fixes"}, "llrrr");
  std::size_t files = 0;
  for (unsigned g = 0; g < options.gliders; ++g) {
    const auto& type = types[g % types.size()];
    const double half = 0.5 * live.field_half_width_m();
    const double x = starts.uniform(-half, half), y = starts.uniform(-half, half);
    const std::uint64_t seed = derive_seed(live.seed(), g);
    auto flight = simulation::simulate_flight(spec, field, type, pilot, x, y, seed);
    flight.id = fmt::format("{}-g{}-{}", spec.name(), g + 1, type.name);
    flight.competition_id = fmt::format("S{}", g + 1);
    std::size_t climbs = 0;
    for (const auto& e : simulation::circling_episodes(flight))
      if (e.duration_s(flight) >= 60.0 && e.gain_m(flight) >= 30.0) ++climbs;
    for (unsigned interval : options.intervals_s) {
      for (bool tas : tas_modes) {
        simulation::LoggerOptions lo;
        lo.interval_s = interval;
        lo.tas = tas;
        const auto log = simulation::record_igc(flight, lo, derive_seed(seed, interval * 2 + (tas ? 1 : 0)));
        const std::string stem = fmt::format("{}-{}s{}", flight.id, interval, tas ? "" : "-notas");
        const std::string path = (fs::path(options.igc_dir) / (stem + ".igc")).string();
        report::write_text(path, flightlog::igc_text(log));
        report::write_json(simulation::truth_path_of(path), simulation::truth_json(flight, log, field, lo));
        table.row({stem + ".igc", type.name, fmt::format("{:.2f}", flight.steps.back().t_s / 3600.0),
                   fmt::format("{}", climbs), fmt::format("{}", log.fixes.size())});
        ++files;
      }
    }
    spdlog::info("{}: {} ({:.2f} h, {} circling climbs of 60 s and 30 m or more, ended at {:.0f} m)", flight.id,
                 type.name, flight.steps.back().t_s / 3600.0, climbs, flight.steps.back().z_m);
  }
  report::write_text((fs::path(options.igc_dir) / "flights.md").string(),
                     fmt::format("# Simulated flights of {}\n\nEach log has its truth beside it (`<log>.truth.json`): the "
                                 "true w at each fix and the thermals' centres over time.\n\n{}",
                                 spec.name(), table.str()));
  spdlog::info("{} logs with their truth in {}", files, options.igc_dir);
  return 0;
}

namespace {

CommandRun add_simulate(CLI::App& app) {
  auto options = std::make_shared<SimulateOptions>();
  options->scenario = std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/scenario-xc.textproto";
  auto* c = app.add_subcommand("simulate", "simulated flights through a scenario's thermals, as IGC logs with their truth");
  c->add_option("scenario", options->scenario, "experiment file (its live { } block)")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  c->add_option("--igc", options->igc_dir, "write the logs (and their truth) into this folder")->required();
  c->add_option("--gliders", options->gliders, "flights")->capture_default_str()->check(CLI::Range(1u, 10000u));
  c->add_option("--types", options->types,
                "glider types, in turn (discus-2b, ask-21, ka-8, ls-8-18m, paraglider, hang-glider, uav; default the sailplanes)")
      ->delimiter(',');
  c->add_option("--intervals", options->intervals_s, "seconds between fixes (each a log of its own)")
      ->delimiter(',')
      ->capture_default_str();
  c->add_option("--tas", options->tas, "the LX TAS/VAT extensions: with, without, both")
      ->capture_default_str()
      ->check(CLI::IsMember({"with", "without", "both"}));
  return [options] { return run_simulate(*options); };
}

[[maybe_unused]] const bool kSimulateRegistered = register_command({140, "simulate", add_simulate});

}  // namespace

}  // namespace updraft::cli
