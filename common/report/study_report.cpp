#include "report/study_report.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "experiment/aggregate.h"
#include "report/tables.h"

#include <fmt/ranges.h>

namespace updraft::report {

namespace {

std::string who(const std::vector<StudyRow>& rows, bool (*pred)(const experiment::ZoneSummary&)) {
  std::string s;
  std::size_t n = 0;
  for (const auto& r : rows)
    if (pred(r.zones)) {
      s += (s.empty() ? "" : ", ") + r.variant->name;
      ++n;
    }
  return s.empty() ? std::string("none of the variants") : fmt::format("{} of {}: {}", n, rows.size(), s);
}

/// The row that does best on one measure (highest `score`), for a finding nobody reproduces.
const StudyRow* best_on(const std::vector<StudyRow>& rows, double (*score)(const StudyRow&)) {
  const StudyRow* best = nullptr;
  for (const auto& r : rows)
    if (!best || score(r) > score(*best)) best = &r;
  return best;
}

struct Replication {
  std::vector<StudyRow> originals;  ///< the variants, zones by the replicates' thresholds
  std::vector<experiment::ReplicatedFindings> findings;
  experiment::ZoneThresholds thresholds;
};

Replication replicate(const experiment::StudySpec& study, const std::vector<StudyRow>& all) {
  Replication out;
  for (const auto& r : all)
    if (r.variant->replicates.empty()) out.originals.push_back(r);
  for (const auto& name : study.replicated) {
    std::vector<const experiment::ExperimentSpec*> specs;
    std::vector<const results::SweepResults*> results;
    for (const auto& r : all)
      if (r.variant->replicates == name) {
        specs.push_back(&r.variant->spec);
        results.push_back(&r.results);
      }
    if (results.empty()) continue;
    out.findings.push_back(experiment::replicated_findings(name, specs, results));
    const auto& t = out.findings.back().thresholds;
    out.thresholds.spread_m_s = std::max(out.thresholds.spread_m_s.value_or(0.0), *t.spread_m_s);
    out.thresholds.centre_m_s = std::max(out.thresholds.centre_m_s.value_or(0.0), *t.centre_m_s);
  }
  // Every variant judged by the thresholds the replicates set (the largest of theirs).
  if (!out.findings.empty())
    for (auto& r : out.originals) r.zones = experiment::summarise_zones(r.variant->spec, r.results, out.thresholds);
  return out;
}
}  // namespace

namespace {

/// Which variants reproduce each finding, and the one closest to all three.
void write_closest(std::ostream& md, const std::vector<StudyRow>& rows) {
  md << "\n## Which variants reproduce the paper's findings\n\n";
  md << "- maximum width ≈ 0.6 m/s: " << who(rows, [](const auto& z) { return z.width_near_paper; }) << "\n";
  md << "- width varies with alpha: " << who(rows, [](const auto& z) { return z.varies_with_alpha; }) << "\n";
  md << "- zone asymmetric about 0: " << who(rows, [](const auto& z) { return z.asymmetric; }) << "\n";
  md << "- all three at once: "
     << who(rows, [](const auto& z) { return z.width_near_paper && z.varies_with_alpha && z.asymmetric; }) << "\n";

  // The closest variant, with its distance in each term.
  const StudyRow* closest = nullptr;
  double closest_d = std::numeric_limits<double>::infinity();
  for (const auto& r : rows) {
    const double d = experiment::distance_to_paper(r.variant->spec, r.zones).total();
    if (d < closest_d) {
      closest_d = d;
      closest = &r;
    }
  }
  md << "\n## The variant closest to all three\n\n";
  md << "Distance: per finding, relative to what it asks: the maximum width's distance from the paper's 0.6 m/s, "
        "over 0.6 m/s; the spread over alpha short of two grid steps, over two steps (0 above); the mean centre "
        "short of half a grid step from 0, over half a step (0 beyond, or where the extents above and below 0 "
        "differ by a step). The paper gives a number only for the width; for the spread and the asymmetry only "
        "that they exist, so a variant that shows them is as close as it can be. The distance is the norm of the "
        "three.\n\n";
  std::vector<const StudyRow*> all_three;
  for (const auto& r : rows)
    if (r.zones.width_near_paper && r.zones.varies_with_alpha && r.zones.asymmetric) all_three.push_back(&r);
  std::sort(all_three.begin(), all_three.end(), [](const StudyRow* a, const StudyRow* b) {
    return experiment::distance_to_paper(a->variant->spec, a->zones).total() <
           experiment::distance_to_paper(b->variant->spec, b->zones).total();
  });
  if (closest) {
    const auto d = experiment::distance_to_paper(closest->variant->spec, closest->zones);
    const auto& z = closest->zones;
    md << fmt::format("**{}** ({}): distance {:.2f}: maximum width {:.3f} m/s at alpha {} deg against the paper's 0.6 "
                      "(term {:.2f}); spread over alpha {:.3f} m/s (term {:.2f}); mean centre {:+.3f} m/s (term "
                      "{:.2f}).\n",
                      closest->variant->name,
                      closest->variant->overrides.empty() ? "the base" : "`" + closest->variant->overrides + "`",
                      d.total(), z.max_width_m_s, z.max_alpha_deg, d.width, z.spread_m_s, d.spread, z.mean_centre_m_s,
                      d.centre);
    if (all_three.size() > 1) {
      md << "\nAll that reproduce the three findings, closest first:";
      for (const auto* r : all_three)
        md << fmt::format(" {} ({:.2f}, {:.3f} m/s);", r->variant->name,
                          experiment::distance_to_paper(r->variant->spec, r->zones).total(), r->zones.max_width_m_s);
      md << "\n";
    }
  }
}

/// A finding no variant reproduces: which came nearest, and what holds it back.
void write_unreproduced(std::ostream& md, const std::vector<StudyRow>& rows, const experiment::ExperimentSpec& base,
                        const Replication& replication) {
  const bool replicated = !replication.findings.empty();
  const bool any_width = std::any_of(rows.begin(), rows.end(), [](const auto& r) { return r.zones.width_near_paper; });
  const bool any_spread = std::any_of(rows.begin(), rows.end(), [](const auto& r) { return r.zones.varies_with_alpha; });
  const bool any_asym = std::any_of(rows.begin(), rows.end(), [](const auto& r) { return r.zones.asymmetric; });
  if (!rows.empty() && (!any_width || !any_spread || !any_asym)) {
    md << "\n## What no variant reproduces\n\n";
    const double step = base.proto.sweep().w_eval_step_m_s();
    if (!any_width) {
      const auto* b = best_on(rows, [](const StudyRow& r) { return -std::abs(r.zones.max_width_m_s - 0.6); });
      md << fmt::format(
          "- **Maximum width ≈ 0.6 m/s.** The nearest is {} with {:.3f} m/s. The width is set by how steep the trained "
          "tanh is around its decision point, which grows with the training length and falls with the noise on the "
          "inputs; the variants that move it (noise, epochs, learning rate, data) move it past 0.6 m/s or short of it "
          "together with the other findings.\n",
          b->variant->name, b->zones.max_width_m_s);
    }
    if (!any_spread) {
      const auto* b = best_on(rows, [](const StudyRow& r) { return r.zones.spread_m_s; });
      md << fmt::format(
          "- **The width varies with alpha.** The largest spread over alpha is {:.3f} m/s ({}), against the {:.3f} "
          "m/s (two grid steps, or above the seed-to-seed noise where replicated) the finding asks. Each alpha's network is trained and judged on inputs at that "
          "alpha alone: the angle changes the steady glide only by offsets (V_s, V, K, theta are constants at one "
          "alpha), which the scaling of the inputs removes, so every alpha poses nearly the same problem in w; only "
          "gamma = atan2(V_Y, V_G) bends differently with the ground speed, a second-order effect.\n",
          b->zones.spread_m_s, b->variant->name, replicated ? *replication.thresholds.spread_m_s : 2 * step);
    }
    if (!any_asym) {
      const auto* b = best_on(rows, [](const StudyRow& r) { return std::abs(r.zones.mean_centre_m_s); });
      md << fmt::format(
          "- **The zone is asymmetric about w = 0.** The largest mean centre is {:+.3f} m/s ({}), against the "
          "{:.3f} m/s (half a grid step, or above the seed-to-seed noise where replicated) the finding asks. The teacher changes sign at w = 0 and the training w "
          "are spread on both sides, so the trained decision point sits near 0; what skews the training "
          "distribution skews the zone.\n",
          b->zones.mean_centre_m_s, b->variant->name, replicated ? *replication.thresholds.centre_m_s : 0.5 * step);
    }
  }
}

/// The findings over the replicates' seeds: what holds on enough of them.
void write_replication(std::ostream& md, const experiment::StudySpec& study, const Replication& replication) {
  const std::size_t need = static_cast<std::size_t>(std::ceil(experiment::kReplicatedShare * static_cast<double>(study.seeds) - 1e-9));
  md << fmt::format(
      "\n## Replicated over {} seeds\n\nEach replicated variant swept again from {} sweep seeds (its own, and the "
      "ones after it), every run's output at each control w the mean over {} noisy draws of the control inputs "
      "(none with ideal sensors): what holds on one seed but not on another is noise. Thresholds, per variant: "
      "the spread over alpha must exceed three times the seed-to-seed standard deviation of the width at one "
      "alpha (the range noise alone gives a handful of alphas), and at least two grid steps; the mean centre three "
      "times its seed-to-seed standard deviation, and at least half a grid step. A finding holds when it does on "
      "{} seeds of {} or more.\n\n",
      study.seeds, study.seeds, study.variants.back().spec.proto.sweep().control_noise_draws() > 1
                                    ? fmt::format("{}", study.variants.back().spec.proto.sweep().control_noise_draws())
                                    : std::string("1"),
      need, study.seeds);
  MarkdownTable t({"variant", "seeds", "max width (m/s), mean ± sd", "widest alpha (seeds)", "width sd at one alpha",
                   "spread threshold", "centre threshold", "≈ 0.6 at most", "varies with alpha", "asymmetric"},
                  "lrrrrrrrrr");
  for (const auto& f : replication.findings)
    t.row({f.variant, fmt::format("{}", f.seeds), fmt::format("{:.3f} ± {:.3f}", f.mean_max_width_m_s, f.sd_max_width_m_s),
           fmt::format("{} deg ({} of {})", f.widest_alpha_deg, f.widest_alpha_agrees, f.seeds),
           fmt::format("{:.4f}", f.width_sd_m_s), fmt::format("{:.3f}", *f.thresholds.spread_m_s),
           fmt::format("{:.3f}", *f.thresholds.centre_m_s), fmt::format("{} of {}", f.width_near_paper, f.seeds),
           fmt::format("{} of {}", f.varies_with_alpha, f.seeds), fmt::format("{} of {}", f.asymmetric, f.seeds)});
  md << t.str();
  md << "\n### The study's answer, seed by seed\n\n";
  std::vector<std::string> all_hold;
  for (const auto& f : replication.findings) {
    const bool width = f.width_near_paper >= need, varies = f.varies_with_alpha >= need, asym = f.asymmetric >= need;
    if (width && varies && asym) all_hold.push_back(f.variant);
    md << fmt::format("- **{}**: maximum width ≈ 0.6 m/s {} ({} of {} seeds); varies with alpha {} ({} of {}; its "
                      "widest alpha is {} deg on {} of them); asymmetric {} ({} of {}, mean centre {:+.3f} m/s).\n",
                      f.variant, width ? "holds" : "fails", f.width_near_paper, f.seeds, varies ? "holds" : "fails",
                      f.varies_with_alpha, f.seeds, f.widest_alpha_deg, f.widest_alpha_agrees, asym ? "holds" : "fails",
                      f.asymmetric, f.seeds, f.mean_centre_m_s);
  }
  if (!all_hold.empty()) {
    md << fmt::format("\nThe paper's three findings hold together, on {} seeds of {} or more, for: {}.\n", need, study.seeds,
                      fmt::format("{}", fmt::join(all_hold, ", ")));
  } else {
    md << fmt::format("\nNo replicated variant reproduces all three findings on {} seeds of {}.", need, study.seeds);
    std::size_t width = 0, varies = 0, asym = 0;
    for (const auto& f : replication.findings) {
      width += f.width_near_paper >= need;
      varies += f.varies_with_alpha >= need;
      asym += f.asymmetric >= need;
    }
    if (varies == 0)
      md << " The width's variation with alpha fails on every one: the spread over alpha stays within three times "
            "the seed-to-seed noise of the width at a single alpha, and the widest alpha moves from seed to seed, "
            "so the alpha-dependence one seed shows is noise.";
    if (width == 0) {
      const auto nearest = std::min_element(replication.findings.begin(), replication.findings.end(), [](const auto& a, const auto& b) {
        return std::abs(a.mean_max_width_m_s - 0.6) < std::abs(b.mean_max_width_m_s - 0.6);
      });
      md << fmt::format(" No replicated variant's maximum width stays within 25 % of 0.6 m/s (0.45 ... 0.75 m/s) on enough "
                        "seeds: the nearest, {}, has {:.3f} ± {:.3f} m/s over its seeds, {} of them within.",
                        nearest->variant, nearest->mean_max_width_m_s, nearest->sd_max_width_m_s, nearest->width_near_paper);
    }
    if (asym == 0) md << " No replicated variant's zone is off-centre by more than its seed-to-seed noise on enough seeds.";
    md << "\n";
  }
}

}  // namespace

std::string render_study_report(const experiment::StudySpec& study, const std::vector<StudyRow>& all_rows,
                                const std::string& how) {
  const auto replication = replicate(study, all_rows);
  const auto& rows = replication.originals;
  std::ostringstream md;
  md << "# Study: " << study.name << "\n\n";
  const auto& base = study.variants.front().spec;
  const double grid_step = base.proto.sweep().w_eval_step_m_s();
  const bool replicated = !replication.findings.empty();
  md << fmt::format(
      "Base experiment: `{}`; each variant changes it by its overrides (the experiment's text format): one axis "
      "at a time, and grids of several axes together. Each has its own folder here with report.md, results.pb and "
      "plots; swept {}. Zone: as each variant's sweep.zone_definition says (the base: {}). The paper's findings, as "
      "tested here: the maximum width is within 25 % of 0.6 m/s; the width varies with alpha by more than {}; the "
      "zone is asymmetric about w = 0 (its mean centre beyond {}, or its extents above and below 0 differing by "
      "twice that).\n\n",
      study.base, how, experiment::zone_definition_text(base),
      replicated ? fmt::format("{:.3f} m/s (three times the seed-to-seed spread of the width at one alpha, from the "
                               "replicates below)", *replication.thresholds.spread_m_s)
                 : std::string("two grid steps"),
      replicated ? fmt::format("{:.3f} m/s (three times the seed-to-seed spread of the mean centre)", *replication.thresholds.centre_m_s)
                 : fmt::format("half a grid step ({:.3f} m/s)", 0.5 * grid_step));
  MarkdownTable t({"variant", "axis", "overrides", "max width (m/s) at alpha", "spread over alpha (m/s)",
                   "mean centre (m/s)", "extent above / below 0 (m/s)", "≈ 0.6 at most", "varies with alpha",
                   "asymmetric", "distance to the paper"},
                  "lllrrrrcccr");
  for (const auto& r : rows) {
    const auto& z = r.zones;
    const auto d = experiment::distance_to_paper(r.variant->spec, z);
    t.row({r.variant->name, r.variant->axis.empty() ? "–" : r.variant->axis,
           r.variant->overrides.empty() ? "(base)" : "`" + r.variant->overrides + "`",
           fmt::format("{:.3f} at {} deg", z.max_width_m_s, z.max_alpha_deg), fmt::format("{:.3f}", z.spread_m_s),
           fmt::format("{:+.3f}", z.mean_centre_m_s), fmt::format("{:.3f} / {:.3f}", z.mean_above_m_s, z.mean_below_m_s),
           yes_no(z.width_near_paper), yes_no(z.varies_with_alpha), yes_no(z.asymmetric), fmt::format("{:.2f}", d.total())});
  }
  md << t.str();

  write_closest(md, rows);
  write_unreproduced(md, rows, base, replication);
  if (replicated) write_replication(md, study, replication);
  md << "\nFiles: `study.json`, `zones.csv` (per variant and alpha, the headline zone), `study.png` (zone width and "
        "centre against alpha, per variant), and one folder per variant (and per replicate).\n";
  return md.str();
}

void write_study_report(const experiment::StudySpec& study, const std::vector<StudyRow>& rows, const std::string& root,
                        const std::string& how) {
  {
    CsvWriter csv(root + "/zones.csv", {"variant", "axis", "alpha_deg", "width_m_s", "centre_m_s", "lo_m_s", "hi_m_s"});
    for (const auto& r : rows)
      for (const auto& a : r.results.alpha()) {
        const auto& z = experiment::headline_zone(r.variant->spec, a);
        csv.row({r.variant->name, r.variant->axis, fmt::format("{}", a.alpha_deg()), fmt::format("{:.4f}", z.width_m_s()),
                 fmt::format("{:.4f}", z.centre_m_s()), fmt::format("{:.4f}", z.lo_m_s()), fmt::format("{:.4f}", z.hi_m_s())});
      }
    csv.close();
  }
  nlohmann::json j;
  j["study"] = study.source;
  j["variants"] = nlohmann::json::array();
  const auto replication = replicate(study, rows);
  for (const auto& f : replication.findings)
    j["replicated"].push_back({{"variant", f.variant},
                               {"seeds", f.seeds},
                               {"width_sd_m_s", f.width_sd_m_s},
                               {"centre_sd_m_s", f.centre_sd_m_s},
                               {"spread_threshold_m_s", *f.thresholds.spread_m_s},
                               {"centre_threshold_m_s", *f.thresholds.centre_m_s},
                               {"mean_max_width_m_s", f.mean_max_width_m_s},
                               {"sd_max_width_m_s", f.sd_max_width_m_s},
                               {"widest_alpha_deg", f.widest_alpha_deg},
                               {"widest_alpha_agrees", f.widest_alpha_agrees},
                               {"width_near_paper", f.width_near_paper},
                               {"varies_with_alpha", f.varies_with_alpha},
                               {"asymmetric", f.asymmetric}});
  for (const auto& r : replication.originals) {
    const auto& z = r.zones;
    const auto d = experiment::distance_to_paper(r.variant->spec, z);
    j["variants"].push_back({{"name", r.variant->name},
                             {"axis", r.variant->axis},
                             {"overrides", r.variant->overrides},
                             {"max_width_m_s", z.max_width_m_s},
                             {"max_width_alpha_deg", z.max_alpha_deg},
                             {"spread_m_s", z.spread_m_s},
                             {"mean_centre_m_s", z.mean_centre_m_s},
                             {"mean_above_m_s", z.mean_above_m_s},
                             {"mean_below_m_s", z.mean_below_m_s},
                             {"width_near_paper", z.width_near_paper},
                             {"varies_with_alpha", z.varies_with_alpha},
                             {"asymmetric", z.asymmetric},
                             {"distance_to_paper", {{"width", d.width}, {"spread", d.spread}, {"centre", d.centre}, {"total", d.total()}}}});
  }
  write_json(root + "/study.json", j);
  write_text(root + "/study.md", render_study_report(study, rows, how));
}

std::size_t write_learned_study_report(const experiment::StudySpec& study, const std::vector<StudyRow>& rows,
                                       const std::string& root, const std::string& how) {
  std::vector<std::size_t> order(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) order[i] = i;
  auto chosen = [&](std::size_t i) -> const results::LearnedRun& {
    const auto& l = rows[i].results.learned();
    return l.run(static_cast<int>(l.chosen_run()));
  };
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return chosen(a).cost_s_per_hour() < chosen(b).cost_s_per_hour(); });
  MarkdownTable t({"variant", "axis", "overrides", "cost (s per hour)", "false alarms per hour", "mean delay (s)",
                   "cores missed", "rising in sink", "loss", "thresholds"},
                  "lllrrrrrrl");
  nlohmann::json j;
  j["study"] = study.source;
  for (std::size_t i : order) {
    const auto& r = rows[i];
    const auto& c = chosen(i);
    t.row({r.variant->name, r.variant->axis.empty() ? "–" : r.variant->axis,
           r.variant->overrides.empty() ? "(base)" : "`" + r.variant->overrides + "`", fmt::format("{:.0f}", c.cost_s_per_hour()),
           fmt::format("{:.1f}", c.false_alarms_per_hour()), fmt::format("{:.2f}", c.mean_delay_s()),
           fmt::format("{:.0f} %", 100 * c.missed_fraction()), fmt::format("{:.1f} %", 100 * c.rising_in_sink_fraction()),
           fmt::format("{:.4f}", c.loss()), fmt::format("{:.1f} / {:.1f}", c.rising_on(), c.rising_off())});
    j["variants"].push_back({{"name", r.variant->name},
                             {"axis", r.variant->axis},
                             {"overrides", r.variant->overrides},
                             {"chosen_run", r.results.learned().chosen_run()},
                             {"cost_s_per_hour", c.cost_s_per_hour()},
                             {"false_alarms_per_hour", c.false_alarms_per_hour()},
                             {"mean_delay_s", c.mean_delay_s()},
                             {"missed_fraction", c.missed_fraction()},
                             {"rising_in_sink_fraction", c.rising_in_sink_fraction()},
                             {"loss", c.loss()}});
  }
  const std::size_t best = order.empty() ? 0 : order.front();
  j["best"] = rows.empty() ? "" : rows[best].variant->name;
  std::ostringstream md;
  md << "# Study: " << study.name << "\n\n";
  md << fmt::format("A search over the settings of a learned thermal detector: base `{}`, each variant changed by its "
                    "overrides (one axis at a time, and grids), swept {}. Every variant's runs are models trained on "
                    "the same flights; a variant is judged by its best run on the validation flights: the soaring time "
                    "a pilot following its calls would lose per hour (false alarms, delays, cores missed, circling in sink; see each "
                    "variant's report.md). Best first.\n\n",
                    study.base, how);
  md << t.str();
  if (!rows.empty())
    md << fmt::format("\nBest: **{}**; its model is `model.pb` here (and in `{}/`).\n", rows[best].variant->name,
                      rows[best].variant->name);
  write_json(root + "/study.json", j);
  write_text(root + "/study.md", md.str());
  return best;
}

}  // namespace updraft::report
