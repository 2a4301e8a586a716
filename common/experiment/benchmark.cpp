#include "experiment/benchmark.h"

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <filesystem>
#include <regex>
#include <set>

#include "simulation/flight_set.h"
#include "experiment/detector_settings.h"
#include "experiment/learned.h"
#include "simulation/simulate.h"
#include "experiment/study.h"
#include "flightlog/reading.h"
#include "util/error.h"
#include "util/rng.h"
#include "util/text_file.h"

namespace updraft::experiment {

namespace fs = std::filesystem;

namespace {

std::string resolve(const std::string& base_dir, const std::string& p) {
  fs::path path(p);
  if (path.is_relative()) path = fs::path(base_dir) / path;
  return path.lexically_normal().string();
}

/// The set's flights as a source: defaults filled, each value in its range.
void check_flights(const std::string& where, config::LearnedSource& src, const ExperimentSpec& scenario) {
  const auto fail = [&](const std::string& field, const std::string& why) {
    throw InputError(fmt::format("{}.flights.{}: {}", where, field, why));
  };
  if (!src.scenario().empty()) fail("scenario", "unused here: the set's scenario says where they fly");
  if (!src.has_igc()) src.set_igc(true);
  if (!src.has_flights()) src.set_flights(8);
  if (src.flights() < 1 || src.flights() > 10000) fail("flights", fmt::format("{} is out of range; allowed 1 ... 10000", src.flights()));
  if (!src.has_tas_fraction()) src.set_tas_fraction(0.5);
  if (!(src.tas_fraction() >= 0.0 && src.tas_fraction() <= 1.0))
    fail("tas_fraction", fmt::format("{} is out of range; allowed 0 ... 1", src.tas_fraction()));
  const double sigma0 = scenario.proto.live().turbulence_sigma_m_s();
  if (!src.has_turbulence_sigma_max_m_s()) src.set_turbulence_sigma_max_m_s(sigma0);
  if (!(src.turbulence_sigma_max_m_s() >= sigma0 && src.turbulence_sigma_max_m_s() <= 10.0))
    fail("turbulence_sigma_max_m_s", fmt::format("{} is out of range; allowed {} (the scenario's) ... 10 m/s",
                                                 src.turbulence_sigma_max_m_s(), sigma0));
  if (!src.has_vario_noise_max_m_s()) src.set_vario_noise_max_m_s(0.1);
  if (!(src.vario_noise_max_m_s() >= 0.1 && src.vario_noise_max_m_s() <= 5.0))
    fail("vario_noise_max_m_s", fmt::format("{} is out of range; allowed 0.1 ... 5 m/s", src.vario_noise_max_m_s()));
  if (src.has_swing_max_m_s() && !(src.swing_max_m_s() >= 0.0 && src.swing_max_m_s() <= 5.0))
    fail("swing_max_m_s", fmt::format("{} is out of range; allowed 0 ... 5 m/s", src.swing_max_m_s()));
  for (const double v : src.fix_interval_s()) {
    if (!(v >= scenario.proto.live().step_s() && v <= 60.0))
      fail("fix_interval_s", fmt::format("{} s is out of range; allowed {} (the scenario's step) ... 60 s", v,
                                         scenario.proto.live().step_s()));
    if (src.igc() && std::abs(v - std::round(v)) > 1e-9) fail("fix_interval_s", fmt::format("{} s: an IGC log's fixes are whole seconds apart", v));
  }
  for (const auto& t : src.glider_type()) {
    try {
      (void)simulation::glider_type(t, scenario);
    } catch (const InputError& e) {
      fail("glider_type", e.what());
    }
  }
}

/// The paired difference of a method's per-flight ratio from the best's (the same flights):
/// sum(num) / sum(den) of each, resampled together.
template <typename Num, typename Den>
simulation::Interval paired(const std::vector<Judged>& a, const std::vector<Judged>& b, Num num, Den den, std::uint64_t seed,
                unsigned resamples) {
  std::vector<double> an, ad, bn, bd;
  for (std::size_t i = 0; i < a.size(); ++i) {
    an.push_back(num(a[i]));
    ad.push_back(den(a[i]));
    bn.push_back(num(b[i]));
    bd.push_back(den(b[i]));
  }
  return simulation::paired_ratio_difference(an, ad, bn, bd, seed, resamples);
}

}  // namespace

std::vector<detection::Method> hand_made_methods() {
  return {detection::Method::kNetto, detection::Method::kLocator, detection::Method::kEkf};
}

BenchmarkSpec load_benchmark(const std::string& path) {
  BenchmarkSpec spec;
  spec.path = path;
  const std::string text = read_text_file(path, "benchmark manifest");
  config::Benchmark b;
  if (const auto error = parse_text_format(text, b)) throw InputError(fmt::format("{}:{}", path, *error));
  const std::string base = fs::path(path).parent_path().empty() ? "." : fs::path(path).parent_path().string();
  static const std::regex kName("[A-Za-z0-9_-]+");
  if (!std::regex_match(b.name(), kName))
    throw InputError(fmt::format("{}: name: '{}' must be letters, digits, '-' or '_'", path, b.name()));
  spec.name = b.name();
  if (b.training().empty()) throw InputError(fmt::format("{}: training: missing; the detector-training experiment", path));
  const std::string training = resolve(base, b.training());
  if (!fs::is_regular_file(training)) throw InputError(fmt::format("{}: training: '{}' is not a readable file", path, training));
  spec.training = load_experiment(training);
  if (!spec.training.learned())
    throw InputError(fmt::format("{}: training: '{}' trains no detector (it has no learned block)", path, training));
  for (int c = 0; c < b.candidate_size(); ++c) {
    const std::string p = resolve(base, b.candidate(c));
    if (!fs::is_regular_file(p)) throw InputError(fmt::format("{}: candidate[{}]: '{}' is not a readable file", path, c, p));
    if (!load_experiment(p).learned())
      throw InputError(fmt::format("{}: candidate[{}]: '{}' trains no detector (it has no learned block)", path, c, p));
    spec.candidates.push_back(p);
  }
  if (spec.candidates.empty()) spec.candidates.push_back(training);
  spec.bootstrap_seed = b.has_bootstrap_seed() ? b.bootstrap_seed() : 1;
  spec.bootstrap_resamples = b.has_bootstrap_resamples() ? b.bootstrap_resamples() : 2000;
  if (spec.bootstrap_resamples < 100 || spec.bootstrap_resamples > 100000)
    throw InputError(fmt::format("{}: bootstrap_resamples: {} is out of range; allowed 100 ... 100000", path, spec.bootstrap_resamples));
  if (b.set_size() == 0) throw InputError(fmt::format("{}: set: missing; at least one held-out set", path));
  std::set<std::string> names;
  for (int i = 0; i < b.set_size(); ++i) {
    auto s = b.set(i);
    const std::string where = fmt::format("{}: set[{}]", path, i);
    BenchmarkSetSpec out;
    if (!std::regex_match(s.name(), kName))
      throw InputError(fmt::format("{}.name: '{}' must be letters, digits, '-' or '_'", where, s.name()));
    if (!names.insert(s.name()).second) throw InputError(fmt::format("{}.name: '{}' names two sets", where, s.name()));
    out.name = s.name();
    out.what = s.what();
    if (s.real_flights().empty() == s.scenario().empty())
      throw InputError(fmt::format("{} ('{}'): give either a scenario (simulated flights) or real_flights (a folder of logs)",
                                   where, s.name()));
    if (!s.real_flights().empty()) {
      out.real = true;
      out.real_flights_dir = resolve(base, s.real_flights());
      if (!fs::is_directory(out.real_flights_dir) && s.skip_if_missing()) {
        out.missing = true;
        spec.sets.push_back(std::move(out));
        continue;
      }
      if (!fs::is_directory(out.real_flights_dir))
        throw InputError(fmt::format("{}.real_flights: '{}' is not a folder", where, out.real_flights_dir));
      for (const auto& e : fs::directory_iterator(out.real_flights_dir))
        if (e.is_regular_file() && e.path().extension() == ".igc") out.real_logs.push_back(e.path().string());
      std::sort(out.real_logs.begin(), out.real_logs.end());
      if (out.real_logs.empty()) throw InputError(fmt::format("{}.real_flights: no .igc files in '{}'", where, out.real_flights_dir));
      // Held out by construction: a validation log is taken out of the logs judged.
      for (int v = 0; v < s.validation_logs_size(); ++v) {
        const std::string& name = s.validation_logs(v);
        const auto it = std::find_if(out.real_logs.begin(), out.real_logs.end(),
                                     [&](const std::string& p) { return fs::path(p).filename() == name; });
        if (it == out.real_logs.end()) {
          const bool named = std::any_of(out.validation_logs.begin(), out.validation_logs.end(),
                                         [&](const std::string& p) { return fs::path(p).filename() == name; });
          throw InputError(fmt::format("{}.validation_logs[{}]: '{}' {}", where, v, name,
                                       named ? "is named twice" : fmt::format("is no .igc file of '{}'", out.real_flights_dir)));
        }
        out.validation_logs.push_back(*it);
        out.real_logs.erase(it);
      }
      if (out.real_logs.empty())
        throw InputError(fmt::format("{}.validation_logs: every log of '{}' is a validation log; none is left to judge", where,
                                     out.real_flights_dir));
      spec.sets.push_back(std::move(out));
      continue;
    }
    out.scenario_path = resolve(base, s.scenario());
    if (!fs::is_regular_file(out.scenario_path))
      throw InputError(fmt::format("{}.scenario: '{}' is not a readable file", where, out.scenario_path));
    if (!s.has_seed()) throw InputError(fmt::format("{}.seed: missing; a held-out set draws its flights from a seed of its own", where));
    out.seed = s.seed();
    out.overrides = s.overrides();
    auto scenario = load_experiment(out.scenario_path);
    if (scenario.learned())
      throw InputError(fmt::format("{}.scenario: '{}' trains a detector itself; a set is a scenario to fly", where, out.scenario_path));
    if (!out.overrides.empty()) {
      config::Experiment merged = scenario.proto;
      if (const auto error = apply_overrides(merged, out.overrides))
        throw InputError(fmt::format("{}.overrides: {}", where, *error));
      std::string merged_text;
      google::protobuf::TextFormat::PrintToString(merged, &merged_text);
      scenario = parse_experiment(merged_text, fmt::format("{} (set {})", out.scenario_path, out.name),
                                  fs::path(out.scenario_path).parent_path().string());
    }
    out.flights = s.flights();
    check_flights(where, out.flights, scenario);
    out.closed_loop_gliders = s.closed_loop_gliders();
    if (out.closed_loop_gliders > 10000)
      throw InputError(fmt::format("{}.closed_loop_gliders: {} is out of range; allowed 0 ... 10000", where, out.closed_loop_gliders));
    out.scenario = std::move(scenario);
    // Held out by construction: not a training or validation source flown from its seed.
    const auto& l = spec.training.proto.learned();
    for (int si = 0; si < l.source_size(); ++si) {
      if (spec.training.learned_scenarios.at(static_cast<std::size_t>(si)) == out.scenario_path &&
          out.seed == spec.training.proto.sweep().seed())
        throw InputError(fmt::format(
            "{}: set '{}' ({}, seed {}) is also the training experiment's source {} ({}: its training and validation "
            "flights are that scenario flown from that seed); a held-out set needs a seed of its own",
            path, out.name, out.scenario_path, out.seed, si, training));
    }
    for (const auto& other : spec.sets)
      if (!other.real && other.scenario_path == out.scenario_path && other.overrides == out.overrides && other.seed == out.seed)
        throw InputError(fmt::format("{}: sets '{}' and '{}' are the same flights (scenario, overrides and seed)", path, other.name,
                                     out.name));
    spec.sets.push_back(std::move(out));
  }
  return spec;
}

namespace {

/// A method's options as tuned, the flight's polar aside.
const detection::DetectorOptions& tuned(const BenchmarkResult& r, std::size_t m) { return r.tunings.at(m).options; }

void judge_simulated(const BenchmarkSpec& spec, const BenchmarkSetSpec& s, BenchmarkResult& r, BenchmarkSet& out) {
  const auto& l = spec.training.proto.learned();
  const std::uint64_t seed = derive_seed(derive_seed(s.seed, name_key("benchmark")), name_key(s.name));
  const auto flights = simulation::record_flights(*s.scenario, s.flights, s.flights.flights(), seed, l.polar_error());
  const auto costs = learned_costs(spec.training);
  out.flights = flights.size();
  for (const auto& f : flights) out.hours += f.hours();
  for (std::size_t m = 0; m < r.labels.size(); ++m) {
    BenchmarkMethod bm;
    bm.label = r.labels[m];
    bm.method = tuned(r, m).method;
    bm.hand_made = bm.method != detection::Method::kLearned;
    std::vector<FlightCalls> calls;
    for (auto& run : run_detector(tuned(r, m), flights)) calls.push_back(std::move(run.calls));
    for (const auto& c : calls) bm.per_flight.push_back(judge_flight(c, costs));
    bm.judged = judge_calls(calls, costs);
    out.methods.push_back(std::move(bm));
  }
  for (std::size_t m = 0; m < out.methods.size(); ++m)
    if (out.methods[m].hand_made && out.methods[m].judged.cost < out.methods[out.best_hand_made].judged.cost) out.best_hand_made = m;
  // Paired intervals over the flights: cost (seconds per hour), false alarms per hour, delay.
  const auto& best = out.methods[out.best_hand_made].per_flight;
  const auto hours = [](const Judged& j) { return j.hours; };
  for (auto& bm : out.methods) {
    const std::uint64_t k = derive_seed(spec.bootstrap_seed, name_key(s.name + "/" + bm.label));
    const unsigned n = spec.bootstrap_resamples;
    bm.cost_diff = paired(bm.per_flight, best, [](const Judged& j) { return j.cost * j.hours; }, hours, derive_seed(k, 1), n);
    bm.false_alarms_diff = paired(bm.per_flight, best, [](const Judged& j) { return static_cast<double>(j.false_alarms); },
                                  hours, derive_seed(k, 2), n);
    bm.delay_diff = paired(bm.per_flight, best, [](const Judged& j) { return j.delay_sum_s; },
                           [](const Judged& j) { return static_cast<double>(j.detected); }, derive_seed(k, 3), n);
  }
  if (s.closed_loop_gliders == 0) return;
  // Closed loop: the scenario's aircraft, its gliders from the set's seed.
  ExperimentSpec scenario = *s.scenario;
  scenario.proto.mutable_live()->set_seed(derive_seed(seed, name_key("closed loop")));
  simulation::CompareOptions o;
  o.gliders = s.closed_loop_gliders;
  o.alpha_rad = scenario.alpha_rad(0);
  o.closed_loop = true;
  const auto polar = detection::SinkPolar::from_aircraft(scenario.aircraft);
  // One method of each kind per run (the options are the method's): the hand-made ones
  // together, then each candidate; every run's gliders the same (paired).
  const auto fly = [&](const std::vector<std::size_t>& which) {
    o.methods.clear();
    o.per_method.clear();
    for (const auto m : which) {
      o.methods.push_back(out.methods[m].method);
      o.per_method[out.methods[m].method] = tuned(r, m);
    }
    o.policy = simulation::ClosedLoopPolicy::kCommon;
    auto common = simulation::compare_detectors(scenario, polar, o);
    o.policy = simulation::ClosedLoopPolicy::kOwn;
    auto own = simulation::compare_detectors(scenario, polar, o);
    for (std::size_t i = 0; i < which.size(); ++i) {
      out.methods[which[i]].common = std::move(common.methods[i]);
      out.methods[which[i]].own = std::move(own.methods[i]);
    }
  };
  std::vector<std::size_t> hand;
  for (std::size_t m = 0; m < out.methods.size(); ++m)
    if (out.methods[m].hand_made) hand.push_back(m);
  fly(hand);
  for (std::size_t m = 0; m < out.methods.size(); ++m)
    if (!out.methods[m].hand_made) fly({m});
  std::size_t best_closed = 0;
  for (std::size_t m = 0; m < out.methods.size(); ++m)
    if (out.methods[m].hand_made &&
        out.methods[m].common->altitude_gain_m_per_h > out.methods[best_closed].common->altitude_gain_m_per_h)
      best_closed = m;
  out.best_closed = best_closed;
  const auto gains = [](const simulation::MethodComparison& c, std::vector<double>& gain, std::vector<double>& hours) {
    for (const auto& g : c.gliders) {
      gain.push_back(g.gain_m);
      hours.push_back(g.hours);
    }
  };
  std::vector<double> bg, bh;
  gains(*out.methods[best_closed].common, bg, bh);
  for (std::size_t m = 0; m < out.methods.size(); ++m) {
    std::vector<double> g, h;
    gains(*out.methods[m].common, g, h);
    out.methods[m].gain_diff = simulation::paired_ratio_difference(
        g, h, bg, bh, derive_seed(spec.bootstrap_seed, name_key(s.name + "/closed/" + out.methods[m].label)),
        spec.bootstrap_resamples);
  }
}

void judge_real(const BenchmarkSpec& spec, const BenchmarkSetSpec& s, BenchmarkResult& r, BenchmarkSet& out) {
  const auto logs = read_real_logs(s.real_logs);
  const auto validation = read_real_logs(s.validation_logs);
  std::vector<RealLog> every(logs);
  every.insert(every.end(), validation.begin(), validation.end());
  const auto costs = learned_costs(spec.training);
  out.flights = every.size();
  for (const auto& l : every) out.hours += l.hours;
  out.held_out_flights = logs.size();
  for (const auto& l : logs) out.held_out_hours += l.hours;
  for (const auto& l : validation) {
    out.validation_logs.push_back(l.name);
    out.validation_hours += l.hours;
  }
  const auto rate = [](const flightlog::YardstickScore& y) {
    return y.sinking_hours > 0 ? static_cast<double>(y.false_starts) / y.sinking_hours : 0.0;
  };
  for (std::size_t m = 0; m < r.labels.size(); ++m) {
    BenchmarkMethod bm;
    bm.label = r.labels[m];
    bm.method = tuned(r, m).method;
    bm.hand_made = bm.method != detection::Method::kLearned;
    const auto judged = judge_on_real(tuned(r, m), every, costs);
    bm.real = judged.score;
    bm.flights_over_80 = judged.flights_over_80;
    if (!validation.empty()) {
      // Its settings for real logs, from the validation logs alone, judged once on the others.
      const bool at_netto = r.at_netto && m == *r.at_netto;
      bm.real_tuning = tune_on_real(tuned(r, m), validation, costs, at_netto ? &out.methods.front().real_tuning->judged : nullptr);
      if (at_netto && !bm.real_tuning->matched) bm.real_tuning->setting += " (none as early as netto's: the least cost)";
      bm.real_tuned = judge_on_real(bm.real_tuning->options, logs, costs);
      bm.real_untuned = judge_on_real(tuned(r, m), logs, costs);
      bm.real_target_tuning = tune_on_real_to_target(tuned(r, m), validation, costs);
      if (!bm.real_target_tuning->matched) bm.real_target_tuning->setting += " (none meets the rule: the least cost)";
      bm.real_target_tuned = judge_on_real(bm.real_target_tuning->options, logs, costs);
    }
    out.methods.push_back(std::move(bm));
  }
  for (std::size_t m = 0; m < out.methods.size(); ++m)
    if (out.methods[m].hand_made && rate(out.methods[m].real) < rate(out.methods[out.best_hand_made].real)) out.best_hand_made = m;
}

}  // namespace

BenchmarkResult run_benchmark(const BenchmarkSpec& spec, const std::vector<Candidate>& candidates) {
  if (candidates.empty()) throw InputError("benchmark: no learned detector to judge");
  BenchmarkResult r;
  // Every method's settings, chosen on the training experiment's validation flights alone.
  const auto data = learned_data(spec.training);
  r.validation_flights = data->validation_flights.size();
  r.validation_hours = data->validation_hours;
  const auto costs = learned_costs(spec.training);
  for (const auto m : hand_made_methods()) {
    detection::DetectorOptions base;
    base.method = m;
    r.labels.push_back(detection::method_name(m));
    r.tunings.push_back(tune_method(base, data->validation_flights, costs));
  }
  const std::size_t first = r.tunings.size();
  for (const auto& c : candidates) {
    if (!c.model.detector)
      throw InputError(fmt::format("benchmark: model {} ({}) is no learned detector (checkpoint format 3)", c.model.model_id, c.label));
    detection::DetectorOptions base;
    base.method = detection::Method::kLearned;
    base.model = c.model;
    r.labels.push_back(c.label);
    r.model_ids.push_back(c.model.model_id);
    r.tunings.push_back(tune_method(base, data->validation_flights, costs));
    if (r.tunings.back().judged.cost < r.tunings[first + r.chosen].judged.cost) r.chosen = r.model_ids.size() - 1;
  }
  {
    // The chosen one again, at tuned netto's operating point on the same validation flights.
    const auto& c = candidates[r.chosen];
    detection::DetectorOptions base;
    base.method = detection::Method::kLearned;
    base.model = c.model;
    auto t = tune_method(base, data->validation_flights, costs, &r.tunings.front().judged);
    if (!t.matched) t.setting += " (none as early as netto's: the least cost)";
    r.labels.push_back(c.label + " at netto's delay");
    r.tunings.push_back(std::move(t));
    r.at_netto = r.tunings.size() - 1;
  }
  for (const auto& s : spec.sets) {
    BenchmarkSet out;
    out.name = s.name;
    out.what = s.what;
    out.real = s.real;
    out.missing = s.missing;
    if (s.missing) {
      r.sets.push_back(std::move(out));
      continue;
    }
    if (s.real) judge_real(spec, s, r, out);
    else judge_simulated(spec, s, r, out);
    r.sets.push_back(std::move(out));
  }
  return r;
}

namespace {

/// The methods that ship: the hand-made ones and the chosen candidate (indexes into labels).
std::vector<std::size_t> shipped(const BenchmarkResult& r) {
  std::vector<std::size_t> out;
  for (std::size_t m = 0; m < hand_made_methods().size(); ++m) out.push_back(m);
  out.push_back(hand_made_methods().size() + r.chosen);
  return out;
}

}  // namespace

config::DetectorSettings simulated_settings(const BenchmarkSpec& spec, const BenchmarkResult& r) {
  config::DetectorSettings out;
  out.set_chosen_on(fmt::format("the {} validation flights ({:.1f} h) of {}; learned: model {}", r.validation_flights,
                                r.validation_hours, spec.training.source, r.model_ids.at(r.chosen)));
  for (const auto m : shipped(r)) *out.add_method() = settings_of(r.tunings[m].options, r.tunings[m].setting);
  return out;
}

std::optional<config::DetectorSettings> real_settings(const BenchmarkResult& r, bool by_target) {
  for (const auto& s : r.sets) {
    if (!s.real || s.missing || s.validation_logs.empty()) continue;
    config::DetectorSettings out;
    std::string logs;
    for (const auto& l : s.validation_logs) logs += (logs.empty() ? "" : ", ") + l;
    out.set_chosen_on(fmt::format("the {} validation logs of real set {} ({}; {:.1f} h){}; learned: model {}", s.validation_logs.size(),
                                  s.name, logs, s.validation_hours,
                                  by_target ? fmt::format(", by the real-log targets' rule (fewest false starts calling {:g} % "
                                                          "of the thermals, at most {} logs over 80 % \"rising\")",
                                                          100.0 * RealTarget{}.called_share, RealTarget{}.flights_over_80)
                                            : "",
                                  r.model_ids.at(r.chosen)));
    for (const auto m : shipped(r)) {
      const auto& t = by_target ? s.methods.at(m).real_target_tuning : s.methods.at(m).real_tuning;
      *out.add_method() = settings_of(t->options, t->setting);
    }
    return out;
  }
  return std::nullopt;
}

}  // namespace updraft::experiment
