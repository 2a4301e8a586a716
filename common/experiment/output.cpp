#include "experiment/output.h"

#include "experiment/study.h"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include <atomic>

#include "experiment/aggregate.h"
#include "experiment/sweep.h"
#include "util/error.h"
#include "util/subprocess.h"
#include "util/units.h"

namespace updraft::experiment {
namespace fs = std::filesystem;
namespace {

void write_file(const fs::path& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << content;
  out.close();
  if (!out) throw std::runtime_error(fmt::format("{}: write failed", path.string()));
}

std::string glide_csv_row(const results::GlidePoint& g) {
  return fmt::format("{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.0f}\n", g.alpha_deg(),
                     g.lift_coefficient(), g.drag_coefficient(), g.lift_to_drag(), g.glide_angle_deg(),
                     g.airspeed_m_s(), g.horizontal_airspeed_m_s(), g.sink_rate_m_s(), g.reynolds_number());
}

constexpr const char* kGlideHeader =
    "alpha_deg,lift_coefficient,drag_coefficient,lift_to_drag,glide_angle_deg,airspeed_m_s,"
    "horizontal_airspeed_m_s,sink_rate_m_s,reynolds_number\n";

std::string zones_csv(const results::SweepResults& r) {
  std::string out = "alpha_deg,definition,found,lo_m_s,hi_m_s,width_m_s,centre_m_s\n";
  for (const auto& a : r.alpha()) {
    for (auto [name, z] : {std::pair{"median_uncertain", &a.zone_median()},
                           std::pair{"misclassified", &a.zone_misclassified()}, std::pair{"mean_uncertain", &a.zone_mean()},
                           std::pair{"band_uncertain", &a.zone_band()}}) {
      out += fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{:.6g}\n", a.alpha_deg(), name, z->found() ? 1 : 0,
                         z->lo_m_s(), z->hi_m_s(), z->width_m_s(), z->centre_m_s());
    }
  }
  return out;
}

std::string margins_csv(const results::SweepResults& r) {
  std::string out =
      "alpha_deg,w_m_s,delta_mean_pct,delta_std_pct,delta_p5_pct,delta_p25_pct,delta_p50_pct,delta_p75_pct,"
      "delta_p95_pct,misclassification_rate,output_median\n";
  for (const auto& a : r.alpha()) {
    for (const auto& m : a.margin()) {
      out += fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", a.alpha_deg(),
                         m.w_m_s(), m.delta_mean_pct(), m.delta_std_pct(), m.delta_p5_pct(), m.delta_p25_pct(),
                         m.delta_p50_pct(), m.delta_p75_pct(), m.delta_p95_pct(), m.misclassification_rate(),
                         m.output_median());
    }
  }
  return out;
}

}  // namespace

std::string shipped_experiment(const std::string& name) {
  return std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/" + name + ".textproto";
}

std::string model_root(const std::string& out_dir) {
  const auto parent = std::filesystem::path(out_dir).parent_path();
  return parent.empty() ? "." : parent.string();
}

std::string train_shipped_model(const std::string& name, const std::string& out_dir) {
  return train_model(shipped_experiment(name), model_root(out_dir));
}

std::string train_model(const std::string& experiment, const std::string& out_root) {
  const auto spec = load_experiment(experiment);
  spdlog::info("no --model: training one first ({} runs of {})", spec.total_runs(), spec.name());
  SweepOutputs outputs;
  std::atomic<bool> never{false};
  run_all_in_process(spec, outputs, {}, never);
  auto outcome = finish_sweep(spec, outputs);
  const std::string dir = out_root + "/" + spec.name() + "-model";
  OutputOptions o;
  o.plots = false;
  write_output_folder(spec, outcome, dir, o);
  return dir + "/model.pb";
}

std::string plot_script_path() {
  if (const char* p = std::getenv("UPDRAFT_PLOT_SCRIPT")) return p;
  return std::string(UPDRAFT_SOURCE_DIR) + "/scripts/plot_report.py";
}

void draw_plots(const std::string& folder, const OutputOptions& options) {
  const std::string script = plot_script_path();
  if (!fs::is_regular_file(script)) throw InputError(fmt::format("{}: plotting script not found", script));
  if (access(options.python.c_str(), X_OK) != 0) {
    throw InputError(fmt::format("{}: no Python interpreter for the plots (install python3-matplotlib)", options.python));
  }
  const int rc = Subprocess({options.python, script, folder}).wait(std::chrono::minutes(10));
  if (rc != 0) throw std::runtime_error(fmt::format("plotting failed ({} {} {} exited {})", options.python, script, folder, rc));
}

namespace {

std::string render_learned_report(const ExperimentSpec& spec, const SweepOutcome& outcome, const OutputOptions& options) {
  const auto& l = spec.proto.learned();
  const auto& r = outcome.results.learned();
  std::ostringstream md;
  md << fmt::format("# updraft detector training: {}\n\n", spec.name());
  md << fmt::format("Computed {} from `{}`: {} runs (models) of a {} detector, seed {}. Each run trains on the same {} "
                    "training samples (balanced to {:.0f} % rising, where the true w >= {} m/s) from the sources' "
                    "training flights, and is judged on {} validation samples ({:.1f} h of other flights, {} encounters "
                    "with a core, w >= 1 m/s) by the "
                    "soaring time a pilot following its calls would lose per hour: {} s per false alarm, {} times the "
                    "delay of each core encounter, {} s per core missed, {} times each second of \"rising\" where the air "
                    "does not rise. Its thresholds are set to the least of it.\n\n",
                    options.how_computed, spec.source, spec.runs(),
                    config::LearnedTraining::Model_Name(l.model()), spec.proto.sweep().seed(), r.training_samples(),
                    100 * l.rising_fraction(), l.label_w_m_s(), r.validation_samples(), r.validation_hours(), r.validation_encounters(),
                    l.false_alarm_cost_s(), l.delay_cost(), l.miss_cost_s(), l.sink_cost());
  md << "## Sources\n\n";
  for (int i = 0; i < l.source_size(); ++i) {
    const auto& s = l.source(i);
    std::string types, intervals;
    for (const auto& t : s.glider_type()) types += (types.empty() ? "" : ", ") + t;
    for (double v : s.fix_interval_s()) intervals += (intervals.empty() ? "" : ", ") + fmt::format("{:g}", v);
    md << fmt::format("- `{}`: {} training and {} validation flights, {} ({}), recorded by {}{}\n",
                      spec.learned_scenarios.at(static_cast<std::size_t>(i)), s.flights(), s.validation_flights(),
                      types.empty() ? (s.igc() ? "the sailplanes" : "the scenario's aircraft") : types,
                      intervals.empty() ? "default intervals" : "every " + intervals + " s",
                      s.igc() ? "an IGC logger" : "an autopilot",
                      s.igc() ? fmt::format(", {:.0f} % of the logs with TAS and TE vario", 100 * s.tas_fraction()) : "");
  }
  md << "\n## Runs\n\n| run | loss | accuracy | false alarms per hour | mean delay (s) | cores missed | rising in sink | rising above / until below | cost (s per hour) |\n";
  md << "|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& run : r.run()) {
    md << fmt::format("| {}{} | {:.4f} | {:.3f} | {:.1f} | {:.1f} | {:.0f} % | {:.1f} % | {:.1f} / {:.1f} | {:.0f} |\n",
                      run.run_index(), run.run_index() == r.chosen_run() ? " (chosen)" : "", run.loss(), run.accuracy(),
                      run.false_alarms_per_hour(), run.mean_delay_s(), 100 * run.missed_fraction(),
                      100 * run.rising_in_sink_fraction(), run.rising_on(), run.rising_off(), run.cost_s_per_hour());
  }
  md << fmt::format("\n## Exported model\n\n`model.pb`, id `{}`: run {}; {}. Run it with `updraft-detector --method "
                    "learned --model model.pb` (the aircraft's polar from `--polar` or the experiment).\n",
                    outcome.model.model_id, outcome.model.provenance.run_index, outcome.model.provenance.selection);
  return md.str();
}

}  // namespace

std::string render_report(const ExperimentSpec& spec, const SweepOutcome& outcome, const OutputOptions& options) {
  if (spec.learned()) return render_learned_report(spec, outcome, options);
  const auto& r = outcome.results;
  std::ostringstream md;
  md << fmt::format("# updraft sweep: {}\n\n", spec.name());
  md << fmt::format("Computed {} from `{}`: {} angles of attack x {} runs = {} train/evaluate runs, seed {}.\n\n",
                    options.how_computed, spec.source, spec.alpha_deg.size(), spec.runs(), spec.total_runs(),
                    spec.proto.sweep().seed());
  const auto& ac = spec.aircraft;
  md << fmt::format("## Aircraft: {}\n\n", ac.name);
  md << fmt::format("Polar `{}`, mass {} kg, wing area {} m², chord {} m, span {} m (aspect ratio {:.1f}), "
                    "span efficiency {}, parasite drag coefficient {}, wing incidence {} deg.\n\n",
                    spec.polar_path, ac.mass_kg, ac.wing_area_m2, ac.chord_m, ac.span_m, ac.aspect_ratio(),
                    spec.proto.aircraft().span_efficiency(), spec.proto.aircraft().parasite_drag_coefficient(),
                    spec.proto.aircraft().wing_incidence_deg());
  md << "Steady glide in still air beside the paper's Reynolds numbers:\n\n";
  md << "| alpha (deg) | airspeed (m/s) | sink rate (m/s) | L/D | Re (ours) | Re (paper) | ours / paper |\n";
  md << "|---:|---:|---:|---:|---:|---:|---:|\n";
  for (auto [a_deg, paper] : {std::pair{-1.0, 123096.0}, std::pair{1.0, 56221.0}, std::pair{5.0, 47113.0}}) {
    if (!ac.covers(deg_to_rad(a_deg)) || !(ac.lift_coefficient(deg_to_rad(a_deg)) > 0)) {
      md << fmt::format("| {} | outside this aircraft's polar | | | | {:.0f} | |\n", a_deg, paper);
      continue;
    }
    const auto g = glide_point(spec, deg_to_rad(a_deg));
    md << fmt::format("| {} | {:.2f} | {:.3f} | {:.1f} | {:.0f} | {:.0f} | {:.3f} |\n", a_deg, g.airspeed_m_s(),
                      g.sink_rate_m_s(), g.lift_to_drag(), g.reynolds_number(), paper, g.reynolds_number() / paper);
  }
  double peak_ld = 0.0;
  double peak_ld_alpha = 0.0;
  for (const auto& p : r.polar()) {
    if (p.alpha_deg() >= -1.0 - 1e-9 && p.alpha_deg() <= 5.0 + 1e-9 && p.lift_to_drag() > peak_ld) {
      peak_ld = p.lift_to_drag();
      peak_ld_alpha = p.alpha_deg();
    }
  }
  md << fmt::format("\nPeak L/D over -1 ... 5 deg: {:.1f} at {:.1f} deg (paper, Fig. 5: a scale up to about 20).\n\n",
                    peak_ld, peak_ld_alpha);

  md << "## Zone of uncertainty against angle of attack (paper Fig. 6)\n\n";
  md << fmt::format("Four definitions of the zone, each the w-interval where: the median output over the runs is "
                    "farther than {0} from its target (median); the mean output is (mean); the 5th or 95th percentile "
                    "of the outputs is (band: the central 90 % of runs); more than {1:.0f} % of the runs give the "
                    "wrong sign (misclassified). The headline figures below read the one the experiment names "
                    "(sweep.zone_definition): {2}. w evaluated from {3} to {4} m/s in steps of {5} m/s.\n\n",
                    spec.proto.sweep().certainty_tolerance(), spec.proto.sweep().misclassification_threshold() * 100,
                    zone_definition_text(spec), spec.w_eval_m_s.front(), spec.w_eval_m_s.back(),
                    spec.proto.sweep().w_eval_step_m_s());
  md << "| alpha (deg) | median zone (m/s) | width | centre | mean zone | width | band zone | width | misclassified zone | width |\n";
  md << "|---:|:---|---:|---:|:---|---:|:---|---:|:---|---:|\n";
  auto interval = [](const results::Zone& z) {
    return z.found() ? fmt::format("[{:+.3f}, {:+.3f}]", z.lo_m_s(), z.hi_m_s()) : std::string("none");
  };
  for (const auto& a : r.alpha()) {
    const auto& z = a.zone_median();
    md << fmt::format("| {} | {} | {:.3f} | {:+.3f} | {} | {:.3f} | {} | {:.3f} | {} | {:.3f} |\n", a.alpha_deg(),
                      interval(z), z.width_m_s(), z.centre_m_s(), interval(a.zone_mean()), a.zone_mean().width_m_s(),
                      interval(a.zone_band()), a.zone_band().width_m_s(), interval(a.zone_misclassified()),
                      a.zone_misclassified().width_m_s());
  }
  const auto zs = summarise_zones(spec, r);
  md << "\n## Headline figures beside the paper's\n\n";
  md << "| finding | paper | measured here |\n|:---|:---|:---|\n";
  md << fmt::format("| maximum zone width | 0.6 m/s | {:.3f} m/s at alpha {} deg (ratio {:.2f}) |\n", zs.max_width_m_s,
                    zs.max_alpha_deg, zs.max_width_m_s / 0.6);
  const std::string varies =
      !zs.varies_with_alpha ? fmt::format("essentially not: spread {:.3f} m/s, within two grid steps", zs.spread_m_s)
                            : fmt::format("yes: spread {:.3f} m/s", zs.spread_m_s);
  md << fmt::format("| width varies with alpha | yes | {:.3f} ... {:.3f} m/s (narrowest at {} deg); {} |\n",
                    zs.min_width_m_s, zs.max_width_m_s, zs.min_alpha_deg, varies);
  const std::string asym = zs.asymmetric ? "asymmetric" : "symmetric to within half a grid step";
  md << fmt::format("| zone not symmetric about w = 0 | yes | mean centre {:+.3f} m/s; mean extent above 0: {:.3f} "
                    "m/s, below 0: {:.3f} m/s; {} |\n",
                    zs.mean_centre_m_s, zs.mean_above_m_s, zs.mean_below_m_s, asym);
  const auto& noise = spec.noise;
  if (noise.airspeed_m_s == 0 && noise.ground_speed_m_s == 0 && noise.vertical_speed_m_s == 0 && noise.alpha_rad == 0) {
    md << "\nWith ideal sensors, at a fixed angle of attack only V_Y and gamma change with w; every other input is "
          "constant over the training set and standardisation maps it to zero. V_Y = w - V_s differs between angles "
          "only by the offset V_s, which standardisation removes too, so the network learns nearly the same boundary in w at every alpha: any "
          "dependence on alpha or asymmetry left comes from the nonlinearity of gamma = atan2(V_Y, V_G) (stronger at "
          "low ground speed) and from the random training sets. The paper reports a clear dependence and an "
          "asymmetry; where this run shows little of either, that is a measured difference, not a fitted one.\n";
  }
  const double ratio = zs.max_width_m_s / 0.6;
  if (ratio > 2.0 || ratio < 0.5) {
    md << fmt::format(
        "\nThe measured maximum width differs from the paper's 0.6 m/s by more than a factor of two ({:.2f}x). "
        "With ideal sensors the inputs are exact functions of w, so the zone's width is set by how steep the "
        "trained tanh is around its decision point: it needs |S_a| >= atanh(1 - {}) = {:.2f} to count as certain, "
        "so the width is about {:.2f} / (dS_a/dw). That steepness grows with the training length "
        "(epochs x dataset size x learning rate) and shrinks with the spread of w in the training set, none of "
        "which the paper states. Our preset's choice is explained in deploy/experiments/paper.textproto; we "
        "did not tune it to the paper's figure.\n",
        ratio, spec.proto.sweep().certainty_tolerance(), std::atanh(1 - spec.proto.sweep().certainty_tolerance()),
        2 * std::atanh(1 - spec.proto.sweep().certainty_tolerance()));
  }
  md << fmt::format("\n## Exported model\n\n`model.pb`, id `{}`: alpha {} deg, run {}; {}.\n",
                    outcome.model.model_id, outcome.model.provenance.alpha_deg, outcome.model.provenance.run_index,
                    outcome.model.provenance.selection);
  md << "\n## Files\n\n"
        "- `results.pb`, `results.json`: everything above and the per-(alpha, w) statistics (schema "
        "`idl/results.proto`)\n"
        "- `glide.csv` (per swept alpha), `polar.csv` (still-air polar), `margins.csv` (delta statistics per alpha "
        "and w), `zones.csv`\n"
        "- `fig3_cl_cd.png`, `fig4_cl_alpha.png`, `fig5_ld_alpha.png`, `sink_polar.png`, `fig6_zone_alpha.png`, "
        "`fig7_margin_alpha_m0.5.png` ... (delta margins at -0.5, 0, 1, 2 deg where the grid has them)\n";
  return md.str();
}

void write_output_folder(const ExperimentSpec& spec, SweepOutcome& outcome, const std::string& out_dir,
                         const OutputOptions& options) {
  const fs::path target = fs::path(out_dir).lexically_normal();
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const fs::path staging = target.string() + fmt::format(".partial-{}", getpid());
  fs::remove_all(staging);
  fs::create_directories(staging);
  try {
    learning::save_checkpoint(outcome.model, (staging / "model.pb").string());
    outcome.results.set_exported_model_id(outcome.model.model_id);
    std::string bytes;
    if (!outcome.results.SerializeToString(&bytes)) throw std::runtime_error("results: serialisation failed");
    write_file(staging / "results.pb", bytes);
    std::string json;
    google::protobuf::util::JsonPrintOptions json_options;
    json_options.preserve_proto_field_names = true;
    json_options.always_print_primitive_fields = true;
    json_options.add_whitespace = true;
    if (!google::protobuf::util::MessageToJsonString(outcome.results, &json, json_options).ok()) {
      throw std::runtime_error("results: JSON conversion failed");
    }
    write_file(staging / "results.json", json);
    if (spec.learned()) {  // a detector: its model, results and report
      write_file(staging / "report.md", render_report(spec, outcome, options));
    } else {
    std::string glide = kGlideHeader;
    for (const auto& a : outcome.results.alpha()) glide += glide_csv_row(a.glide());
    write_file(staging / "glide.csv", glide);
    std::string polar = kGlideHeader;
    for (const auto& p : outcome.results.polar()) polar += glide_csv_row(p);
    write_file(staging / "polar.csv", polar);
    write_file(staging / "zones.csv", zones_csv(outcome.results));
    write_file(staging / "margins.csv", margins_csv(outcome.results));
    write_file(staging / "report.md", render_report(spec, outcome, options));
    if (options.plots) draw_plots(staging.string(), options);
    }
  } catch (...) {
    fs::remove_all(staging);
    throw;
  }
  // Swap into place: the old folder (if any) goes only after the new one is complete.
  const fs::path old = target.string() + fmt::format(".old-{}", getpid());
  if (fs::exists(target)) fs::rename(target, old);
  fs::rename(staging, target);
  fs::remove_all(old);
}

std::optional<results::SweepResults> finished_sweep(const ExperimentSpec& spec, const std::string& out_dir) {
  std::ifstream in(out_dir + "/results.pb", std::ios::binary);
  if (!in) return std::nullopt;
  results::SweepResults r;
  if (!r.ParseFromIstream(&in)) return std::nullopt;
  if (!google::protobuf::util::MessageDifferencer::Equals(r.experiment(), spec.proto)) return std::nullopt;
  return r;
}

}  // namespace updraft::experiment
