#include "experiment/tuning.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "util/error.h"

namespace updraft::experiment {

namespace {

void finish(Judged& j, const CallCosts& c) {
  j.false_alarms_per_hour = j.hours > 0 ? static_cast<double>(j.false_alarms) / j.hours : 0.0;
  j.mean_delay_s = j.detected ? j.delay_sum_s / static_cast<double>(j.detected) : 0.0;
  j.missed_fraction = j.encounters ? static_cast<double>(j.missed) / static_cast<double>(j.encounters) : 0.0;
  j.rising_in_sink = j.sink_s > 0 ? j.rising_in_sink_s / j.sink_s : 0.0;
  j.cost = j.hours > 0 ? (c.false_alarm_s * static_cast<double>(j.false_alarms) + c.delay * j.delay_sum_s +
                          c.miss_s * static_cast<double>(j.missed) + c.sink * j.rising_in_sink_s) /
                             j.hours
                       : 0.0;
}

/// `base` calling "rising" once its score is above `on`, until at or below `off` (a
/// network's output for the learned method, the low-passed netto for the others), and how
/// that reads.
std::pair<detection::DetectorOptions, std::string> with_thresholds(const detection::DetectorOptions& base, double on, double off,
                                                                   double confirm_s) {
  auto o = base;
  o.confirm_s = confirm_s;
  const std::string confirmed = confirm_s > 0 ? fmt::format(", confirmed after {:g} s", confirm_s) : "";
  if (o.method == detection::Method::kLearned) {
    o.model->detector->rising_on = on;
    o.model->detector->rising_off = off;
    return {o, fmt::format("rising above {:.2f} of its output until below {:.2f}{}", on, off, confirmed)};
  }
  o.netto.threshold_m_s = o.locator.netto.threshold_m_s = on;
  o.netto.off_m_s = o.locator.netto.off_m_s = off;
  return {o, fmt::format("rising above {:.1f} m/s of netto until at or below {:.1f} m/s{}", on, off, confirmed)};
}

/// `setting` with its confirmation time.
std::pair<detection::DetectorOptions, std::string> with_confirmation(detection::DetectorOptions o, std::string setting, double confirm_s) {
  o.confirm_s = confirm_s;
  if (confirm_s > 0) setting += fmt::format(", confirmed after {:g} s", confirm_s);
  return {std::move(o), std::move(setting)};
}

/// The EKF's search: its trigger starts thermalling, and its exit (the climb the circle is
/// expected to give against the McCready setting) ends it. `f(options, setting)` for each.
template <class F>
void for_each_ekf_setting(const detection::DetectorOptions& base, F&& f) {
  for (int a = 0; a < kThresholdSteps; ++a)
    for (const double mc : kEkfMcCready_m_s) {
      auto o = base;
      o.ekf.trigger_m_s = a / 10.0;
      o.ekf.mccready_m_s = mc;
      f(o, fmt::format("thermalling above {:.1f} m/s of netto, leaving below a McCready {:+.1f} m/s", a / 10.0, mc));
    }
}

/// What a search keeps of the settings it tries: the least-cost one, and with a requirement
/// (`meets`), the one with the fewest false alarms among those that meet it (`Traits`: how a
/// judgement is read, simulated or real).
template <class J, class Item, class Traits>
class Pick {
 public:
  explicit Pick(std::function<bool(const J&)> meets = {}) : meets_(std::move(meets)) {}
  void consider(const J& j, const Item& item) {
    // (a NaN cost never wins: as against a first best of +infinity)
    if (!least_ || Traits::cost(j) < Traits::cost(least_->first) || std::isnan(Traits::cost(least_->first)))
      least_.emplace(j, item);
    if (!meets_ || !meets_(j)) return;
    if (!fit_ || Traits::alarms(j) < Traits::alarms(fit_->first) ||
        (Traits::alarms(j) == Traits::alarms(fit_->first) &&
         (Traits::cost(j) < Traits::cost(fit_->first) || std::isnan(Traits::cost(fit_->first)))))
      fit_.emplace(j, item);
  }
  /// The pick, and whether it meets the requirement. A search tries at least one setting.
  const std::pair<J, Item>& picked() const {
    if (!least_) throw std::logic_error("tune: a search that tried no setting");
    return fit_ ? *fit_ : *least_;
  }
  bool matched() const { return fit_.has_value(); }

 private:
  std::function<bool(const J&)> meets_;
  std::optional<std::pair<J, Item>> least_, fit_;
};

/// "Meets `at`" by `Traits`, or no requirement without `at`.
template <class J, class Traits>
std::function<bool(const J&)> meeting(const J* at) {
  if (!at) return {};
  return [at](const J& j) { return Traits::meets(j, *at); };
}

/// A simulated judgement: false alarms counted; it meets another's when it misses no more
/// cores, is on average no later into one, and says "rising" in sinking air no longer (a
/// detector that never stops saying it has one false alarm and no delay).
struct SimulatedTraits {
  static double cost(const Judged& j) { return j.cost; }
  static std::size_t alarms(const Judged& j) { return j.false_alarms; }
  static bool meets(const Judged& j, const Judged& at) {
    return j.missed <= at.missed && j.mean_delay_s <= at.mean_delay_s + 1e-9 && j.rising_in_sink_s <= at.rising_in_sink_s + 1e-9;
  }
};

}  // namespace

Judged judge_flight(const FlightCalls& f, const CallCosts& costs) {
  Judged j;
  std::vector<simulation::TruthSample> truth;
  std::vector<simulation::DetectionSample> calls;
  truth.reserve(f.t_s.size());
  calls.reserve(f.t_s.size());
  for (std::size_t i = 0; i < f.t_s.size(); ++i) {
    truth.push_back({f.t_s[i], f.w_true_m_s[i]});
    calls.push_back({f.t_s[i], f.rising[i] ? learning::Verdict::kRising : learning::Verdict::kUncertain});
    if (i > 0 && f.w_true_m_s[i] <= 0.0) {
      const double dt = f.t_s[i] - f.t_s[i - 1];
      j.sink_s += dt;
      if (f.rising[i]) j.rising_in_sink_s += dt;
    }
  }
  if (truth.empty()) return j;
  const auto s = simulation::score_flight(truth, calls, costs.scoring);
  j.encounters = s.encounters.size();
  j.missed = s.missed;
  j.false_alarms = s.false_alarms;
  j.hours = s.flight_hours;
  for (const auto& e : s.encounters)
    if (e.detected) {
      j.delay_sum_s += e.delay_s;
      ++j.detected;
    }
  finish(j, costs);
  return j;
}


Judged judge_calls(const std::vector<FlightCalls>& flights, const CallCosts& costs) {
  Judged all;
  for (const auto& f : flights) {
    const auto j = judge_flight(f, costs);
    all.encounters += j.encounters;
    all.missed += j.missed;
    all.false_alarms += j.false_alarms;
    all.detected += j.detected;
    all.hours += j.hours;
    all.delay_sum_s += j.delay_sum_s;
    all.sink_s += j.sink_s;
    all.rising_in_sink_s += j.rising_in_sink_s;
  }
  finish(all, costs);
  return all;
}

std::vector<FlightCalls> hysteresis_calls(const std::vector<FlightScores>& flights, double on, double off, OffRule rule) {
  std::vector<FlightCalls> out;
  out.reserve(flights.size());
  for (const auto& f : flights) {
    FlightCalls c{f.t_s, f.w_true_m_s, std::vector<bool>(f.score.size())};
    bool rising = false;
    for (std::size_t i = 0; i < f.score.size(); ++i) {
      rising = rising ? (rule == OffRule::kBelow ? f.score[i] >= off : f.score[i] > off) : f.score[i] > on;
      c.rising[i] = rising;
    }
    out.push_back(std::move(c));
  }
  return out;
}

FlightCalls confirmed(const FlightCalls& calls, double confirm_s) {
  FlightCalls out = calls;
  detection::Confirmation confirmation(confirm_s);
  for (std::size_t i = 0; i < out.rising.size(); ++i) out.rising[i] = confirmation.confirmed(out.t_s[i], out.rising[i]);
  return out;
}

namespace {

std::vector<FlightCalls> confirmed(const std::vector<FlightCalls>& flights, double confirm_s) {
  std::vector<FlightCalls> out;
  out.reserve(flights.size());
  for (const auto& f : flights) out.push_back(confirmed(f, confirm_s));
  return out;
}

}  // namespace

Thresholds best_thresholds(const std::vector<FlightScores>& flights, const ScoreSearch& search, const CallCosts& costs,
                           const Judged* at) {
  Pick<Judged, Thresholds, SimulatedTraits> pick(meeting<Judged, SimulatedTraits>(at));
  for (int a = 0; a < kThresholdSteps; ++a) {
    const double on = search.first_on + a / 10.0;
    for (const double h : kHysteresis) {
      const double off = std::max(search.floor, on - h);
      const auto calls = hysteresis_calls(flights, on, off, search.off_rule);
      for (const double c : kConfirm_s) {
        if (c > 0 && !search.confirm) break;
        const auto j = judge_calls(confirmed(calls, c), costs);
        pick.consider(j, Thresholds{on, off, c, j, false});
      }
    }
  }
  auto best = pick.picked().second;
  best.matched = pick.matched();
  return best;
}

std::vector<DetectorRun> run_detector(const detection::DetectorOptions& options, const std::vector<simulation::RecordedFlight>& flights) {
  const bool netto_score = options.method == detection::Method::kNetto || options.method == detection::Method::kLocator ||
                           options.method == detection::Method::kEkf;
  std::vector<DetectorRun> out;
  out.reserve(flights.size());
  for (const auto& f : flights) {
    auto d = detection::make_detector(options, f.polar);
    DetectorRun r;
    for (std::size_t i = 0; i < f.observations.size(); ++i) {
      const auto c = d->observe(f.observations[i]);
      if (!c) continue;
      const double t = f.observations[i].t_s, w = f.w_true_m_s[i];
      r.calls.t_s.push_back(t);
      r.calls.w_true_m_s.push_back(w);
      r.calls.rising.push_back(c->verdict == learning::Verdict::kRising);
      r.scores.t_s.push_back(t);
      r.scores.w_true_m_s.push_back(w);
      r.scores.score.push_back(netto_score ? c->netto_m_s : c->output);
    }
    out.push_back(std::move(r));
  }
  return out;
}

Tuning tune_method(const detection::DetectorOptions& given, const std::vector<simulation::RecordedFlight>& flights, const CallCosts& costs,
                   const Judged* at) {
  auto base = given;
  base.confirm_s = 0.0;  // the search confirms the method's own calls
  Tuning best;
  switch (base.method) {
    case detection::Method::kNetto:
    case detection::Method::kLocator:
    case detection::Method::kLearned: {
      const bool learned = base.method == detection::Method::kLearned;
      if (learned && (!base.model || !base.model->detector)) throw InputError("tune: the learned method needs its model");
      std::vector<FlightScores> scores;
      for (auto& r : run_detector(base, flights)) scores.push_back(std::move(r.scores));
      const auto t = best_thresholds(scores, learned ? kOutputSearch : kNettoSearch, costs, at);
      auto [o, setting] = with_thresholds(base, t.on, t.off, t.confirm_s);
      best = {std::move(o), std::move(setting), t.judged, kSettingsSearched, t.matched};
      break;
    }
    case detection::Method::kEkf: {
      // Each setting a run of its own; its calls confirmed each way.
      using Item = std::pair<detection::DetectorOptions, std::string>;
      Pick<Judged, Item, SimulatedTraits> pick(meeting<Judged, SimulatedTraits>(at));
      for_each_ekf_setting(base, [&](const detection::DetectorOptions& o, const std::string& setting) {
        std::vector<FlightCalls> calls;
        for (auto& r : run_detector(o, flights)) calls.push_back(std::move(r.calls));
        for (const double c : kConfirm_s) {
          ++best.settings_tried;
          pick.consider(judge_calls(confirmed(calls, c), costs), with_confirmation(o, setting, c));
        }
      });
      const auto& [j, item] = pick.picked();
      best.judged = j;
      best.options = item.first;
      best.setting = item.second;
      best.matched = pick.matched();
      break;
    }
    default:
      throw InputError(fmt::format("tune: {} has no threshold to tune", detection::method_name(base.method)));
  }
  return best;
}

std::vector<RealLog> read_real_logs(const std::vector<std::string>& paths) {
  std::vector<RealLog> out;
  out.reserve(paths.size());
  for (const auto& path : paths) {
    const auto flight = flightlog::read_igc(path);
    RealLog log{std::filesystem::path(path).filename().string(), flightlog::read_flight(flight),
                flightlog::yardstick_track(flight), 0.0};
    const auto& obs = log.reading.track.observations;
    log.hours = obs.empty() ? 0.0 : (obs.back().t_s - obs.front().t_s) / 3600.0;
    out.push_back(std::move(log));
  }
  return out;
}

namespace {

/// A detector on one real log: for each observation it answered, the time, the call, the
/// score its thresholds act on (as run_detector's), and whether an observation it could not
/// answer came before (a gap: the detector starts again there, not "rising").
struct LogRun {
  std::vector<flightlog::CallAt> calls;
  std::vector<double> score;
  std::vector<bool> after_gap;
};

LogRun run_on_log(const detection::DetectorOptions& options, const RealLog& log) {
  const bool netto_score = options.method != detection::Method::kLearned;
  auto d = detection::make_detector(options, log.reading.polar.polar);
  LogRun r;
  bool gap = false;
  for (const auto& o : log.reading.track.observations) {
    const auto c = d->observe(o);
    if (!c) {
      gap = true;
      continue;
    }
    r.calls.push_back({o.t_s, c->verdict});
    r.score.push_back(netto_score ? c->netto_m_s : c->output);
    r.after_gap.push_back(gap);
    gap = false;
  }
  return r;
}

/// The calls a run's scores make with "rising" above `on` until at or below `off` (netto's
/// rule), or, for the learned detector, until below `off` (its rule); not "rising" after a gap.
std::vector<flightlog::CallAt> thresholded(const LogRun& r, double on, double off, bool learned) {
  std::vector<flightlog::CallAt> c(r.calls);
  bool rising = false;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (r.after_gap[i]) rising = false;
    rising = rising ? (learned ? r.score[i] >= off : r.score[i] > off) : r.score[i] > on;
    c[i].verdict = rising ? learning::Verdict::kRising : learning::Verdict::kUncertain;
  }
  return c;
}

/// A run's calls as they are once each "rising" has held `confirm_s` (after a gap it
/// starts again), as the detectors make them.
std::vector<flightlog::CallAt> confirmed_on_log(std::vector<flightlog::CallAt> c, const LogRun& r, double confirm_s) {
  detection::Confirmation confirmation(confirm_s);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (r.after_gap[i]) confirmation.restart();
    const bool rising = c[i].verdict == learning::Verdict::kRising;
    if (!confirmation.confirmed(c[i].t_s, rising) && rising) c[i].verdict = learning::Verdict::kUncertain;
  }
  return c;
}

/// A real-log judgement: false starts counted; it meets another's when it calls as many
/// thermals, on average no later after the circling began (over the thermals called), and
/// says "rising" in sinking straight flight no longer.
struct RealTraits {
  static double cost(const RealJudged& j) { return j.cost; }
  static std::size_t alarms(const RealJudged& j) { return j.score.false_starts; }
  static double mean_late_s(const RealJudged& j) {
    return j.score.called ? j.score.late_sum_s / static_cast<double>(j.score.called) : 0.0;
  }
  static bool meets(const RealJudged& j, const RealJudged& at) {
    return j.score.called >= at.score.called && mean_late_s(j) <= mean_late_s(at) + 1e-9 &&
           j.score.rising_sinking_hours <= at.score.rising_sinking_hours + 1e-12;
  }
};

/// Pools each log's calls (one list per log, in `logs`' order) as the yardstick scores them.
RealJudged pool_real(const std::vector<std::vector<flightlog::CallAt>>& calls, const std::vector<RealLog>& logs,
                     const CallCosts& c) {
  RealJudged j;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const auto y = flightlog::yardstick_score(logs[i].track, calls[i]);
    j.score.thermals += y.thermals;
    j.score.called += y.called;
    j.score.false_starts += y.false_starts;
    j.score.sinking_hours += y.sinking_hours;
    j.score.rising_sinking_hours += y.rising_sinking_hours;
    j.score.rising_share += y.rising_share;
    j.score.late_sum_s += y.late_sum_s;
    j.flights_over_80 += y.rising_share > 0.8;
    j.hours += logs[i].hours;
  }
  if (!logs.empty()) j.score.rising_share /= static_cast<double>(logs.size());
  const double missed = static_cast<double>(j.score.thermals) - static_cast<double>(j.score.called);
  j.cost = j.hours > 0 ? (c.false_alarm_s * static_cast<double>(j.score.false_starts) + c.miss_s * missed +
                          c.delay * j.score.late_sum_s + c.sink * 3600.0 * j.score.rising_sinking_hours) /
                             j.hours
                       : 0.0;
  return j;
}

}  // namespace

RealJudged judge_on_real(const detection::DetectorOptions& options, const std::vector<RealLog>& logs, const CallCosts& costs) {
  std::vector<std::vector<flightlog::CallAt>> calls;
  for (const auto& log : logs) calls.push_back(run_on_log(options, log).calls);
  return pool_real(calls, logs, costs);
}

namespace {

RealTuning search_real(const detection::DetectorOptions& given, const std::vector<RealLog>& logs, const CallCosts& costs,
                       std::function<bool(const RealJudged&)> meets) {
  auto base = given;
  base.confirm_s = 0.0;  // the search confirms the method's own calls
  RealTuning best;
  using Item = std::pair<detection::DetectorOptions, std::string>;
  Pick<RealJudged, Item, RealTraits> pick(std::move(meets));
  const auto consider = [&](const RealJudged& j, const detection::DetectorOptions& o, std::string setting) {
    ++best.settings_tried;
    best.costs.push_back(j.cost);
    pick.consider(j, Item{o, std::move(setting)});
  };
  switch (base.method) {
    case detection::Method::kNetto:
    case detection::Method::kLocator:
    case detection::Method::kLearned: {
      // One run per log; each setting re-reads its scores (as best_thresholds does).
      std::vector<LogRun> runs;
      for (const auto& log : logs) runs.push_back(run_on_log(base, log));
      const bool learned = base.method == detection::Method::kLearned;
      if (learned && (!base.model || !base.model->detector)) throw InputError("tune: the learned method needs its model");
      const double first_on = learned ? kOutputFirstOn : kNettoFirstOn_m_s;
      const double floor = learned ? kOutputFloor : -1e9;
      for (int a = 0; a < kThresholdSteps; ++a) {
        const double on = first_on + a / 10.0;
        for (const double h : kHysteresis) {
          const double off = std::max(floor, on - h);
          std::vector<std::vector<flightlog::CallAt>> calls;
          for (const auto& r : runs) calls.push_back(thresholded(r, on, off, learned));
          for (const double c : kConfirm_s) {
            std::vector<std::vector<flightlog::CallAt>> held;
            for (std::size_t i = 0; i < runs.size(); ++i) held.push_back(confirmed_on_log(calls[i], runs[i], c));
            auto [o, setting] = with_thresholds(base, on, off, c);
            consider(pool_real(held, logs, costs), o, std::move(setting));
          }
        }
      }
      break;
    }
    case detection::Method::kEkf: {
      for_each_ekf_setting(base, [&](const detection::DetectorOptions& o, const std::string& setting) {
        std::vector<LogRun> runs;
        for (const auto& log : logs) runs.push_back(run_on_log(o, log));
        for (const double c : kConfirm_s) {
          std::vector<std::vector<flightlog::CallAt>> held;
          for (const auto& r : runs) held.push_back(confirmed_on_log(r.calls, r, c));
          auto [oc, sc] = with_confirmation(o, setting, c);
          consider(pool_real(held, logs, costs), oc, std::move(sc));
        }
      });
      break;
    }
    default:
      throw InputError(fmt::format("tune: {} has no threshold to tune", detection::method_name(base.method)));
  }
  const auto& [j, item] = pick.picked();
  best.judged = j;
  best.options = item.first;
  best.setting = item.second;
  best.matched = pick.matched();
  return best;
}

}  // namespace

RealTuning tune_on_real(const detection::DetectorOptions& given, const std::vector<RealLog>& logs, const CallCosts& costs,
                        const RealJudged* at) {
  return search_real(given, logs, costs, meeting<RealJudged, RealTraits>(at));
}

bool meets_target(const RealJudged& j, const RealTarget& target) {
  return j.score.thermals > 0 &&
         static_cast<double>(j.score.called) >= target.called_share * static_cast<double>(j.score.thermals) - 1e-9 &&
         j.flights_over_80 <= target.flights_over_80;
}

RealTuning tune_on_real_to_target(const detection::DetectorOptions& given, const std::vector<RealLog>& logs, const CallCosts& costs,
                                  const RealTarget& target) {
  return search_real(given, logs, costs, [target](const RealJudged& j) { return meets_target(j, target); });
}

}  // namespace updraft::experiment
