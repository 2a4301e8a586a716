#include "compare.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <memory>

#include "simulation/compare.h"
#include "experiment/output.h"
#include "report/compare_report.h"
#include "report/tables.h"
#include "util/error.h"
#include "util/units.h"

namespace updraft::cli {
namespace fs = std::filesystem;

int run_compare(const CompareCliOptions& options) {
  std::vector<experiment::ExperimentSpec> specs;
  for (const auto& e : options.experiments) specs.push_back(experiment::load_experiment(e));
  if (specs.empty()) throw InputError("compare: no scenario");
  const std::string dir = options.out_dir.empty() ? "out/" + specs.front().name() + "-compare" : options.out_dir;
  const auto learned = learning::load_checkpoint(options.learned_model.empty() ? experiment::train_shipped_model("learned", dir)
                                                                               : options.learned_model);
  std::vector<simulation::EkfNoise> ekf_grid;
  for (const auto& q : options.ekf_q) {
    if (q.empty()) continue;
    simulation::EkfNoise n;
    double v[4] = {n.q_strength_sd, n.q_other_sd, n.r_m_s, n.initial_position_var_m2};
    // Two to four numbers, colon-separated, and nothing after them.
    int used = 0, got = 0;
    for (; got < 4; ++got) {
      int n = 0;
      if (std::sscanf(q.c_str() + used, got == 0 ? "%lf%n" : ":%lf%n", &v[got], &n) != 1) break;
      used += n;
    }
    if (got < 2 || static_cast<std::size_t>(used) != q.size() || !(v[0] >= 0.0 && v[0] <= 10.0) || !(v[1] >= 0.0 && v[1] <= 100.0) ||
        !(v[2] > 0.0 && v[2] <= 10.0) || !(v[3] > 0.0 && v[3] <= 1e6))
      throw InputError(fmt::format("--ekf-q '{}': Q_STRENGTH_SD:Q_OTHER_SD[:R_M_S[:FIRST_GUESS_VAR_M2]], 0 ... 10, "
                                   "0 ... 100, (0, 10] and (0, 1e6]", q));
    ekf_grid.push_back({v[0], v[1], v[2], v[3]});
  }
  std::vector<report::ScenarioComparison> scenarios;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const auto& spec = specs[i];
    const std::string model_path = options.model.empty() ? experiment::train_model(options.experiments[i], experiment::model_root(dir)) : options.model;
    simulation::CompareOptions o;
    o.gliders = options.gliders;
    o.detector.model = learning::load_checkpoint(model_path);
    o.detector.certainty_tolerance = spec.proto.sweep().certainty_tolerance();
    o.alpha_rad = deg_to_rad(o.detector.model->provenance.alpha_deg);
    o.methods = detection::all_methods();
    o.methods.push_back(detection::Method::kLearned);
    o.learned_model = learned;
    const auto polar = detection::SinkPolar::from_aircraft(spec.aircraft);
    spdlog::info("{}: {} gliders x {} methods, {} s each, open loop{}", spec.name(), o.gliders, o.methods.size(),
                 spec.proto.live().duration_s(), spec.proto.live().closed_loop() ? " and closed loop" : "");
    report::ScenarioComparison sc{&spec, {}, o.gliders, {}};
    o.closed_loop = false;
    sc.runs.push_back(simulation::compare_detectors(spec, polar, o));
    if (spec.proto.live().closed_loop()) {
      o.closed_loop = true;
      sc.runs.push_back(simulation::compare_detectors(spec, polar, o));
    }
    for (const auto& c : sc.runs)
      for (const auto& m : c.methods)
        spdlog::info("  {} {:8} {} encounters, missed {}, delay {} s, {} false alarms/h{}", c.closed_loop ? "closed" : "open",
                     m.method, m.encounters, report::with_interval(m.missed_fraction_i, "{:.2f}"),
                     report::with_interval(m.mean_delay_i, "{:.1f}"), report::with_interval(m.false_alarms_per_hour_i, "{:.1f}"),
                     c.closed_loop ? fmt::format(", {} m/h, climb {} of the ideal", report::with_interval(m.altitude_gain_i, "{:+.0f}"),
                                                 report::with_interval(m.climb_fraction_i, "{:.2f}"))
                                   : "");
    if (!ekf_grid.empty()) {
      sc.ekf_tuning = simulation::tune_ekf(spec, polar, o, ekf_grid);
      for (const auto& e : sc.ekf_tuning)
        spdlog::info("  ekf q {:g}/{:g} r {:g} p0 {:g}: NEES {} open loop{}", e.noise.q_strength_sd, e.noise.q_other_sd,
                     e.noise.r_m_s, e.noise.initial_position_var_m2,
                     report::with_interval(e.open_loop.nees_i, "{:.1f}"),
                     e.closed_loop ? fmt::format(", {} m/h closed loop", report::with_interval(e.closed_loop->altitude_gain_i, "{:+.0f}"))
                                   : "");
    }
    scenarios.push_back(std::move(sc));
  }
  fs::create_directories(dir);
  report::write_compare_report(scenarios, dir);
  if (options.plots) report::plot("plot_compare.py", {dir}, dir);
  spdlog::info("comparison in {}/comparison.md", dir);
  return 0;
}

namespace {

CommandRun add_compare(CLI::App& app) {
  auto options = std::make_shared<CompareCliOptions>();
  for (const char* s : {"sitl-1", "sitl-2", "sitl-3", "scenario-allen"})
    options->experiments.push_back(std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/" + s + ".textproto");
  // ArduPilot's noises, then more process noise, more measurement noise, a vaguer first guess.
  options->ekf_q = {"0.001:0.03", "0.001:1", "0.01:0.03", "0.001:0.03:0.8", "0.001:0.03:0.45:2500",
                    "0.001:0.03:0.8:2500", "0.001:1:0.8:2500"};
  auto no_plots = std::make_shared<bool>(false);
  auto* c = app.add_subcommand("compare", "every detector on the same simulated flights (noise, gusts, closed loop), one table");
  c->add_option("experiment", options->experiments, "scenario files (their live { } blocks), each a section")->capture_default_str();
  c->add_option("--model", options->model, "neuron checkpoint (default: train one on each scenario first)")
      ->check(CLI::ExistingFile);
  c->add_option("--learned-model", options->learned_model,
                "the learned detector's checkpoint (default: train one, deploy/experiments/learned.textproto)")
      ->check(CLI::ExistingFile);
  c->add_option("--ekf-q", options->ekf_q,
                "the EKF's noises to try as well, each Q_STRENGTH_SD:Q_OTHER_SD[:R_M_S[:FIRST_GUESS_VAR_M2]] (\"\" for none)")
      ->capture_default_str();
  c->add_option("--gliders", options->gliders, "gliders per method")->capture_default_str()->check(CLI::Range(1u, 1000u));
  c->add_option("--out", options->out_dir, "output folder (default out/<experiment name>-compare)");
  c->add_flag("--no-plots", *no_plots, "skip the plot");
  return [options, no_plots] {
    options->plots = !*no_plots;
    return run_compare(*options);
  };
}

[[maybe_unused]] const bool kCompareRegistered = register_command({130, "compare", add_compare});

}  // namespace

}  // namespace updraft::cli
