#include "simulation/scoring.h"

#include <algorithm>

namespace updraft::simulation {
namespace {

/// True w at time t: the latest truth sample at or before t (the first one before it).
double truth_at(const std::vector<TruthSample>& truth, double t_s) {
  auto it = std::upper_bound(truth.begin(), truth.end(), t_s,
                             [](double t, const TruthSample& s) { return t < s.t_s; });
  return it == truth.begin() ? truth.front().vertical_m_s : std::prev(it)->vertical_m_s;
}

}  // namespace

FlightScore score_flight(const std::vector<TruthSample>& truth, const std::vector<DetectionSample>& detections,
                         const ScoringOptions& options) {
  FlightScore score;
  if (truth.empty()) return score;
  // Encounters: maximal runs of truth samples in the core; exit at the first sample out.
  bool inside = false;
  for (const auto& s : truth) {
    const bool in_core = s.vertical_m_s >= options.core_threshold_m_s;
    if (in_core && !inside) score.encounters.push_back({s.t_s, truth.back().t_s, false, 0.0});
    if (!in_core && inside) score.encounters.back().exit_s = s.t_s;
    inside = in_core;
  }
  double delay_sum = 0.0;
  std::size_t detected = 0;
  for (auto& e : score.encounters) {
    // (Detections are time-ordered: from the first at or after the entry, to the exit.)
    auto d = std::lower_bound(detections.begin(), detections.end(), e.enter_s,
                              [](const DetectionSample& x, double t) { return x.t_s < t; });
    for (; d != detections.end() && d->t_s <= e.exit_s; ++d) {
      if (d->verdict != learning::Verdict::kRising) continue;
      e.detected = true;
      e.delay_s = d->t_s - e.enter_s;
      break;
    }
    if (e.detected) {
      ++detected;
      delay_sum += e.delay_s;
      score.max_delay_s = std::max(score.max_delay_s, e.delay_s);
    } else {
      ++score.missed;
    }
  }
  score.mean_delay_s = detected ? delay_sum / static_cast<double>(detected) : 0.0;
  // False alarms: a run of "rising" verdicts that starts in air that is not rising.
  bool rising_before = false;
  for (const auto& d : detections) {
    const bool rising = d.verdict == learning::Verdict::kRising;
    if (rising && !rising_before && truth_at(truth, d.t_s) < options.false_alarm_below_m_s) ++score.false_alarms;
    rising_before = rising;
  }
  score.flight_hours = (truth.back().t_s - truth.front().t_s) / 3600.0;
  score.false_alarms_per_hour =
      score.flight_hours > 0 ? static_cast<double>(score.false_alarms) / score.flight_hours : 0.0;
  return score;
}

}  // namespace updraft::simulation
