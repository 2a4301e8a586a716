#include "report/benchmark_report.h"

#include <fmt/format.h>

#include <filesystem>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "experiment/detector_settings.h"
#include "report/compare_report.h"
#include "report/tables.h"

namespace updraft::report {

namespace {

using experiment::BenchmarkMethod;
using experiment::BenchmarkSet;

double false_starts_per_hour(const flightlog::YardstickScore& y) {
  return y.sinking_hours > 0 ? static_cast<double>(y.false_starts) / y.sinking_hours : NAN;
}

bool excludes_zero(const simulation::Interval& i) { return (i.lo > 0.0 && i.hi > 0.0) || (i.lo < 0.0 && i.hi < 0.0); }

std::string method_name(const BenchmarkMethod& m) { return m.label; }

}  // namespace

namespace {

/// What the targets say, gathered over the sets.
struct Targets {
  std::vector<std::string> closed_lines, closed_at_lines, alarm_lines, at_netto_lines, real_lines;
  std::size_t closed_sets = 0, closed_wins = 0, closed_apart = 0, closed_at_wins = 0, closed_at_apart = 0;
};

std::string called_cell(const flightlog::YardstickScore& y) {
  return fmt::format("{} / {} ({:.0f} %)", y.called, y.thermals, y.thermals ? 100.0 * y.called / y.thermals : 0.0);
}
std::string false_starts_cell(const flightlog::YardstickScore& y) {
  return fmt::format("{} ({} in {:.1f} h)", cell(false_starts_per_hour(y), "{:.1f}"), y.false_starts, y.sinking_hours);
}
nlohmann::json real_json(const flightlog::YardstickScore& y, std::size_t over_80) {
  return {{"thermals", y.thermals},         {"called", y.called},         {"false_starts", y.false_starts},
          {"sinking_hours", y.sinking_hours}, {"flights_over_80", over_80}, {"rising_share", y.rising_share}};
}

std::string real_target_line(const std::string& what, const experiment::BenchmarkSet& s, const std::string& label,
                             const flightlog::YardstickScore& learned, std::size_t learned_over_80,
                             const flightlog::YardstickScore& netto) {
  const double n = false_starts_per_hour(netto);
  return fmt::format(
      "{} ({}): {} calls {:.0f} % of the thermals (target >= 90 %), {:.1f} false starts per hour (target <= 12 and <= "
      "a third of netto's {:.1f}, i.e. {:.1f}), {} flights over 80 % \"rising\" (target 0)",
      s.name, what, label, learned.thermals ? 100.0 * learned.called / learned.thermals : 0.0, false_starts_per_hour(learned), n,
      n / 3.0, learned_over_80);
}

/// A set of real flights: each method's thermals called and false starts, by the yardstick;
/// with validation logs, also each method tuned on them, judged on the others.
void real_set_section(std::string& md, const experiment::BenchmarkSet& s, const experiment::BenchmarkMethod* learned,
                      const experiment::BenchmarkMethod* at_netto, nlohmann::json& js, Targets& targets) {
  MarkdownTable t({"method", "thermals called", "false starts per hour of sinking straight flight",
                   "flights over 80 % \"rising\"", "\"rising\" of its calls, mean over flights"},
                  "lrrrr");
  for (const auto& m : s.methods) {
    t.row({method_name(m), called_cell(m.real), false_starts_cell(m.real), fmt::format("{}", m.flights_over_80),
           fmt::format("{:.0f} %", 100.0 * m.real.rising_share)});
    js["methods"][method_name(m)] = real_json(m.real, m.flights_over_80);
  }
  md += fmt::format("Read as `updraft flight` reads them (no polar given: each log's own estimate), scored with the polar-free "
                    "yardstick (`flightlog/yardstick.h`, the rules of `../shared/tools/score_track.py`). Each method with "
                    "the settings of the simulated validation flights, on all {} logs (none of them chose a setting of "
                    "these):\n\n",
                    s.flights) +
        t.str() + "\n";
  const auto& netto = s.methods.front();
  const auto all = fmt::format("all {} logs, settings of the simulated validation flights", s.flights);
  targets.real_lines.push_back(real_target_line(all, s, "learned", learned->real, learned->flights_over_80, netto.real));
  if (at_netto)
    targets.real_lines.push_back(
        real_target_line(all, s, method_name(*at_netto), at_netto->real, at_netto->flights_over_80, netto.real));
  if (s.validation_logs.empty()) return;
  md += fmt::format("Each method's settings for real logs chosen on {} validation logs ({}; {:.1f} h) by the same search, "
                    "judged by the yardstick at the simulated flights' costs (a false start as a false alarm, a thermal "
                    "not called as a core missed, a second of \"rising\" in sinking straight flight as one in sinking "
                    "air, a second a thermal was called after its circling began as a second of delay into a core), then judged once on the {} others ({:.1f} h), beside the settings of the simulated validation "
                    "flights on the same {}:\n\n",
                    s.validation_logs.size(), fmt::join(s.validation_logs, ", "), s.validation_hours, s.held_out_flights,
                    s.held_out_hours, s.held_out_flights);
  MarkdownTable h({"method", "setting for real logs (validation cost, s/h)", "thermals called", "false starts per hour",
                   "flights over 80 % \"rising\"", "simulated flights' settings: thermals called",
                   "simulated flights' settings: false starts per hour"},
                  "llrrrrr");
  for (const auto& m : s.methods) {
    h.row({method_name(m), fmt::format("{} ({:.0f})", m.real_tuning->setting, m.real_tuning->judged.cost),
           called_cell(m.real_tuned.score), false_starts_cell(m.real_tuned.score), fmt::format("{}", m.real_tuned.flights_over_80),
           called_cell(m.real_untuned.score), false_starts_cell(m.real_untuned.score)});
    auto row = real_json(m.real_tuned.score, m.real_tuned.flights_over_80);
    row["setting"] = m.real_tuning->setting;
    row["validation_cost"] = m.real_tuning->judged.cost;
    row["simulated_settings"] = real_json(m.real_untuned.score, m.real_untuned.flights_over_80);
    js["held_out"][method_name(m)] = row;
  }
  md += h.str() + "\n";
  const experiment::RealTarget rule;
  md += fmt::format("The same search on the same validation logs, picking by the real-log targets' own rule instead of the cost: "
                    "among the settings that call at least {:g} % of their thermals with at most {} logs over 80 % \"rising\", "
                    "the fewest false starts (the least cost among equals); judged once on the others:\n\n",
                    100.0 * rule.called_share, rule.flights_over_80);
  MarkdownTable g({"method", "setting for real logs by the targets' rule", "validation: thermals called",
                   "validation: false starts per hour", "thermals called", "false starts per hour", "flights over 80 % \"rising\"",
                   "late after the circling began, mean over thermals called (s)"},
                  "llrrrrrr");
  for (const auto& m : s.methods) {
    const auto& v = m.real_target_tuning->judged.score;
    const auto& y = m.real_target_tuned.score;
    g.row({method_name(m), m.real_target_tuning->setting, called_cell(v), false_starts_cell(v), called_cell(y), false_starts_cell(y),
           fmt::format("{}", m.real_target_tuned.flights_over_80), cell(y.called ? y.late_sum_s / y.called : NAN, "{:.1f}")});
    auto row = real_json(y, m.real_target_tuned.flights_over_80);
    row["setting"] = m.real_target_tuning->setting;
    row["validation"] = real_json(v, m.real_target_tuning->judged.flights_over_80);
    row["late_sum_s"] = y.late_sum_s;
    js["held_out_by_target_rule"][method_name(m)] = row;
  }
  md += g.str() + "\n";
  js["validation_logs"] = s.validation_logs;
  js["validation_hours"] = s.validation_hours;
  js["held_out_flights"] = s.held_out_flights;
  const auto held_out = fmt::format("the {} held-out logs, settings of the real validation logs", s.held_out_flights);
  targets.real_lines.push_back(real_target_line(held_out, s, "learned", learned->real_tuned.score,
                                                learned->real_tuned.flights_over_80, netto.real_tuned.score));
  if (at_netto)
    targets.real_lines.push_back(real_target_line(held_out, s, method_name(*at_netto), at_netto->real_tuned.score,
                                                  at_netto->real_tuned.flights_over_80, netto.real_tuned.score));
  const auto by_rule = fmt::format("the {} held-out logs, settings the real validation logs chose by the targets' rule", s.held_out_flights);
  targets.real_lines.push_back(real_target_line(by_rule, s, "learned", learned->real_target_tuned.score,
                                                learned->real_target_tuned.flights_over_80, netto.real_target_tuned.score));
}

/// A simulated set, open loop against the truth.
void open_loop_section(std::string& md, const experiment::BenchmarkSet& s, const experiment::BenchmarkMethod* learned,
                       const experiment::BenchmarkMethod* at_netto, const experiment::BenchmarkMethod& best, nlohmann::json& js,
                       Targets& targets) {
  MarkdownTable t({"method", "false alarms/h", "mean delay (s)", "cores missed", "cost (s/h)", "cost against the best",
                   "false alarms/h against the best", "delay against the best (s)"},
                  "lrrrrrrr");
  for (const auto& m : s.methods) {
    const bool is_best = &m == &best;
    t.row({method_name(m) + (is_best ? " (best hand-made)" : ""), fmt::format("{:.1f}", m.judged.false_alarms_per_hour),
           fmt::format("{:.1f}", m.judged.mean_delay_s), fmt::format("{} / {}", m.judged.missed, m.judged.encounters),
           fmt::format("{:.0f}", m.judged.cost), is_best ? "–" : with_interval(m.cost_diff, "{:+.0f}"),
           is_best ? "–" : with_interval(m.false_alarms_diff, "{:+.1f}"), is_best ? "–" : with_interval(m.delay_diff, "{:+.1f}")});
    js["methods"][method_name(m)]["open_loop"] = {{"false_alarms_per_hour", m.judged.false_alarms_per_hour},
                                                  {"mean_delay_s", m.judged.mean_delay_s},
                                                  {"missed", m.judged.missed},
                                                  {"encounters", m.judged.encounters},
                                                  {"cost_s_per_h", m.judged.cost},
                                                  {"cost_diff", interval_json(m.cost_diff)},
                                                  {"false_alarms_diff", interval_json(m.false_alarms_diff)},
                                                  {"delay_diff", interval_json(m.delay_diff)}};
  }
  md += "### Open loop, against the truth\n\n" + t.str() + "\n";
  const auto& netto = s.methods.front();
  const auto line = [&](const std::string& label, const experiment::Judged& l) {
    return fmt::format("{}: {} {:.1f} false alarms/h at {:.1f} s into a core, tuned netto {:.1f} at {:.1f} s: {}", s.name, label,
                       l.false_alarms_per_hour, l.mean_delay_s, netto.judged.false_alarms_per_hour, netto.judged.mean_delay_s,
                       l.false_alarms_per_hour < netto.judged.false_alarms_per_hour && l.mean_delay_s <= netto.judged.mean_delay_s
                           ? "met"
                           : "not met");
  };
  targets.alarm_lines.push_back(line("learned", learned->judged));
  if (at_netto) targets.at_netto_lines.push_back(line(method_name(*at_netto), at_netto->judged));
}

/// A simulated set, closed loop: one rule for every method, and each method's own.
void closed_loop_section(std::string& md, const experiment::BenchmarkSet& s, const experiment::BenchmarkMethod* learned,
                         const experiment::BenchmarkMethod* at_netto, nlohmann::json& js, Targets& targets) {
  const auto& bc = s.methods[*s.best_closed];
  MarkdownTable c({"method", "altitude gained per hour (m)", "against the best hand-made", "climb against the ideal",
                   "circling"},
                  "lrrrr");
  MarkdownTable own({"method", "altitude gained per hour (m)", "climb against the ideal", "circling"}, "lrrr");
  for (const auto& m : s.methods) {
    const bool is_best = &m == &bc;
    c.row({method_name(m) + (is_best ? " (best hand-made)" : ""), with_interval(m.common->altitude_gain_i, "{:+.0f}"),
           is_best ? "–" : with_interval(m.gain_diff, "{:+.0f}"), with_interval(m.common->climb_fraction_i, "{:.2f}"),
           fmt::format("{:.0f} %", 100.0 * m.common->circling_fraction)});
    own.row({method_name(m), with_interval(m.own->altitude_gain_i, "{:+.0f}"), with_interval(m.own->climb_fraction_i, "{:.2f}"),
             fmt::format("{:.0f} %", 100.0 * m.own->circling_fraction)});
    js["methods"][method_name(m)]["closed_loop"] = {{"gliders", m.common->flights},
                                                    {"gain_m_per_h", interval_json(m.common->altitude_gain_i)},
                                                    {"gain_diff", interval_json(m.gain_diff)},
                                                    {"own_rule_gain_m_per_h", interval_json(m.own->altitude_gain_i)}};
  }
  md += fmt::format("### Closed loop, one rule for every method ({} gliders each)\n\nEach circles right on \"rising\", "
                    "leaves after the scenario's exit_after_s without it (once min_circling_s has passed) and steers "
                    "its circle onto a locator's estimate: the methods differ only in their calls.\n\n",
                    bc.common->flights) +
        c.str() + "\n### Closed loop, each method's own rule\n\nThe EKF on its own thermalling advice and centre, "
                  "the learned detector with its own centring, the others as above.\n\n" +
        own.str() + "\n";
  const auto line = [&](const experiment::BenchmarkMethod& m) {
    return fmt::format("{}: {} {} m/h against {}'s {} m/h, paired difference {}", s.name, method_name(m),
                       cell(m.common->altitude_gain_m_per_h, "{:+.0f}"), method_name(bc),
                       cell(bc.common->altitude_gain_m_per_h, "{:+.0f}"), with_interval(m.gain_diff, "{:+.0f}"));
  };
  ++targets.closed_sets;
  const bool wins = learned->gain_diff.value > 0.0;
  targets.closed_wins += wins;
  targets.closed_apart += wins && excludes_zero(learned->gain_diff);
  targets.closed_lines.push_back(line(*learned));
  if (!at_netto) return;
  const bool at_wins = at_netto->gain_diff.value > 0.0;
  targets.closed_at_wins += at_wins;
  targets.closed_at_apart += at_wins && excludes_zero(at_netto->gain_diff);
  targets.closed_at_lines.push_back(line(*at_netto));
}

}  // namespace

void write_benchmark_report(const experiment::BenchmarkSpec& spec, const experiment::BenchmarkResult& r,
                            const BenchmarkProvenance& p, const std::string& dir) {
  std::filesystem::create_directories(dir);
  const std::size_t first = experiment::hand_made_methods().size();
  const std::size_t chosen = first + r.chosen;
  std::string models;
  for (std::size_t c = 0; c < r.model_ids.size(); ++c)
    models += fmt::format("{}`{}` (`{}`){}", c ? ", " : "", r.labels[first + c], p.model_paths.at(c), c == r.chosen ? ", chosen" : "");
  std::string md = fmt::format("# Benchmark {}\n\n", spec.name);
  md += fmt::format(
      "Learned models, frozen: {} (ids {}); commit `{}`; manifest `{}`; training experiment `{}`. Where there are several, "
      "the validation flights choose the one that ships (the least cost there, thresholds tuned alike); the benchmark "
      "reports them all, and chooses nothing.\n\n"
      "Held out by construction: no set's flights were seen by any training, validation or threshold choice (each "
      "comes from its set's own seed, every flight through thermals of its own). Every method's settings were chosen "
      "on the training experiment's {} validation flights ({:.1f} h) alone, by the same search (16 thresholds at which "
      "\"rising\" starts, 4 hysteresis steps below them at which it ends; for the EKF its trigger and its exit's "
      "McCready setting; and for every method 4 times its \"rising\" must hold before it is called: {} s) "
      "and the same cost; then each set was scored once. (A real set's validation logs, where it "
      "names any, choose each method's settings for real logs by that search too; those settings are judged on its "
      "other logs alone.) A false alarm is a \"rising\" episode that "
      "starts where the true w is below the label's threshold ({} m/s); a core is w >= 1 m/s. Differences are paired "
      "(the same flights or gliders) from the best tuned hand-made method of each set, with 95 % percentile-bootstrap "
      "intervals ({} resamples).\n\n",
      models, fmt::join(r.model_ids, ", "), p.commit, p.manifest, spec.training.source, r.validation_flights, r.validation_hours,
      fmt::join(experiment::kConfirm_s, ", "),
      spec.training.proto.learned().label_w_m_s(), spec.bootstrap_resamples);
  if (r.at_netto)
    md += fmt::format(
        "`{}` is the chosen model once more, at tuned netto's operating point: of its settings, the one with the fewest "
        "false alarms on the validation flights among those that miss no more cores than tuned netto there, are on "
        "average no later into one, and say \"rising\" in sinking air no longer (on real logs: the fewest false starts "
        "on the validation logs among those calling as many thermals as netto's real-log setting, no later after the "
        "circling began, no longer \"rising\" in sinking straight flight; where none does, the least cost, and its "
        "setting says so). So the two are compared at the same delay, chosen on validation alone.\n\n",
        r.labels.at(*r.at_netto));
  MarkdownTable tuned({"method", "setting chosen on validation", "cost (s/h)", "false alarms/h", "mean delay (s)", "cores missed"},
                      "llrrrr");
  nlohmann::json j;
  j["benchmark"] = spec.name;
  j["model_ids"] = r.model_ids;
  j["model_paths"] = p.model_paths;
  j["chosen"] = r.labels[chosen];
  j["commit"] = p.commit;
  j["manifest"] = p.manifest;
  j["training"] = spec.training.source;
  j["validation_flights"] = r.validation_flights;
  j["validation_hours"] = r.validation_hours;
  for (std::size_t m = 0; m < r.labels.size(); ++m) {
    const auto& t = r.tunings[m];
    tuned.row({r.labels[m] + (m == chosen ? " (chosen)" : ""), t.setting, fmt::format("{:.0f}", t.judged.cost),
               fmt::format("{:.1f}", t.judged.false_alarms_per_hour), fmt::format("{:.1f}", t.judged.mean_delay_s),
               fmt::format("{:.0f} %", 100.0 * t.judged.missed_fraction)});
    j["tuning"][r.labels[m]] = {{"setting", t.setting},
                                                        {"settings_tried", t.settings_tried},
                                                        {"cost_s_per_h", t.judged.cost},
                                                        {"false_alarms_per_hour", t.judged.false_alarms_per_hour},
                                                        {"mean_delay_s", t.judged.mean_delay_s},
                                                        {"missed_fraction", t.judged.missed_fraction}};
  }
  md += "## Settings, chosen on the validation flights\n\n" + tuned.str() + "\n";

  // Targets, gathered over the sets.
  Targets targets;
  for (const auto& s : r.sets) {
    if (s.missing) {
      md += fmt::format("## {}\n\nLeft out: its folder is not there ({}).\n\n", s.name, s.what);
      j["sets"][s.name] = {{"missing", true}};
      continue;
    }
    md += fmt::format("## {}\n\n{}{} flights, {:.1f} h.\n\n", s.name, s.what.empty() ? "" : s.what + ". ", s.flights, s.hours);
    nlohmann::json js;
    js["what"] = s.what;
    js["flights"] = s.flights;
    js["hours"] = s.hours;
    js["real"] = s.real;
    const auto& best = s.methods[s.best_hand_made];
    js["best_hand_made"] = method_name(best);
    const auto* learned = &s.methods.at(chosen);
    const auto* at_netto = r.at_netto ? &s.methods.at(*r.at_netto) : nullptr;
    if (s.real) {
      real_set_section(md, s, learned, at_netto, js, targets);
    } else {
      open_loop_section(md, s, learned, at_netto, best, js, targets);
      if (s.best_closed) closed_loop_section(md, s, learned, at_netto, js, targets);
    }
    j["sets"][s.name] = js;
  }
  md += "## Targets\n\n";
  if (targets.closed_sets) {
    md += fmt::format("- Closed loop (one rule): the learned detector climbs more than the best tuned hand-made method on {} "
                      "of {} sets (target: all), its paired 95 % interval excluding 0 on {} (target: at least half).\n",
                      targets.closed_wins, targets.closed_sets, targets.closed_apart);
    for (const auto& l : targets.closed_lines) md += "  - " + l + "\n";
    if (!targets.closed_at_lines.empty()) {
      md += fmt::format("  - The same model at tuned netto's operating point (not the one that ships: the validation "
                        "flights chose the other) climbs more on {} of {}, excluding 0 on {}:\n",
                        targets.closed_at_wins, targets.closed_sets, targets.closed_at_apart);
      for (const auto& l : targets.closed_at_lines) md += "    - " + l + "\n";
    }
  }
  if (!targets.alarm_lines.empty()) {
    md += "- False alarms (open loop): fewer than tuned netto's, at the same or less delay into a core:\n";
    for (const auto& l : targets.alarm_lines) md += "  - " + l + "\n";
  }
  if (!targets.at_netto_lines.empty()) {
    md += "- False alarms (open loop), the learned detector at tuned netto's operating point (its setting the fewest "
          "false alarms on the validation flights among those missing no more cores than tuned netto there, no "
          "later into one on average, and \"rising\" in sinking air no longer):\n";
    for (const auto& l : targets.at_netto_lines) md += "  - " + l + "\n";
  }
  for (const auto& l : targets.real_lines) md += "- Real flights: " + l + ".\n";
  j["targets"] = {{"closed_loop_sets", targets.closed_sets},
                  {"closed_loop_wins", targets.closed_wins},
                  {"closed_loop_apart", targets.closed_apart},
                  {"closed_loop_at_netto_wins", targets.closed_at_wins},
                  {"closed_loop_at_netto_apart", targets.closed_at_apart}};
  experiment::write_detector_settings(dir + "/settings-simulated.textproto", experiment::simulated_settings(spec, r));
  for (const bool by_target : {false, true}) {
    const auto file = dir + (by_target ? "/settings-real-target.textproto" : "/settings-real.textproto");
    if (const auto real = experiment::real_settings(r, by_target)) experiment::write_detector_settings(file, *real);
    else std::filesystem::remove(file);  // none: not an earlier run's
  }
  write_text(dir + "/benchmark.md", md);
  write_json(dir + "/benchmark.json", j);
}

}  // namespace updraft::report
