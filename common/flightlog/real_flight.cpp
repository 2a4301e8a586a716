#include "flightlog/real_flight.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "detection/kinematics.h"

namespace updraft::flightlog {

namespace {

/// Per observation, the track's change since the previous one (radians, positive right): the
/// recorder's track, or the direction from the previous position (kept from before where the
/// aircraft did not move a metre: no direction in that).
std::vector<double> track_turns(const Track& track) {
  const auto& o = track.observations;
  const std::size_t n = o.size();
  std::vector<double> course(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    if (std::isfinite(o[i].track_rad)) {
      course[i] = o[i].track_rad;
    } else if (i > 0 && std::hypot(o[i].x_m - o[i - 1].x_m, o[i].y_m - o[i - 1].y_m) >= 1.0) {
      course[i] = std::atan2(o[i].x_m - o[i - 1].x_m, o[i].y_m - o[i - 1].y_m);
    } else {
      course[i] = i > 0 ? course[i - 1] : 0.0;
    }
  }
  if (n > 1 && !std::isfinite(o[0].track_rad)) course[0] = course[1];
  std::vector<double> turn(n, 0.0);
  for (std::size_t i = 1; i < n; ++i) turn[i] = detection::wrap_pi(course[i] - course[i - 1]);
  return turn;
}

}  // namespace

std::vector<bool> circling_mask(const Track& track, const ClimbOptions& options) {
  const auto& o = track.observations;
  const std::size_t n = o.size();
  const auto turn = track_turns(track);
  // Circling where a trailing window holds min_turn of turning one way; the samples of
  // that window that turned at all (at least a full turn in 90 s) are the episode.
  std::vector<bool> mask(n, false);
  constexpr double kMinTurnRate_rad_s = 2.0 * M_PI / 90.0;
  std::size_t lo = 0;
  double sum = 0.0;  // signed turn over (t - window, t]
  for (std::size_t i = 0; i < n; ++i) {
    sum += turn[i];
    while (lo < i && o[lo].t_s <= o[i].t_s - options.window_s) sum -= turn[lo++];
    if (std::abs(sum) < options.min_turn_rad) continue;
    for (std::size_t j = std::max<std::size_t>(lo, 1); j <= i; ++j) {
      const double dt = o[j].t_s - o[j - 1].t_s;
      if (dt > 0 && std::abs(turn[j]) / dt >= kMinTurnRate_rad_s && (turn[j] > 0) == (sum > 0)) mask[j] = true;
    }
  }
  // Merge episodes separated by short gaps.
  std::size_t last_on = n;
  for (std::size_t i = 0; i < n; ++i) {
    if (!mask[i]) continue;
    if (last_on < n && i > last_on + 1 && o[i].t_s - o[last_on].t_s <= options.merge_gap_s)
      for (std::size_t j = last_on + 1; j < i; ++j) mask[j] = true;
    last_on = i;
  }
  return mask;
}

std::vector<Climb> find_climbs(const Track& track, const ClimbOptions& options) {
  const auto mask = circling_mask(track, options);
  const auto& o = track.observations;
  std::vector<Climb> climbs;
  for (std::size_t i = 0; i < o.size();) {
    if (!mask[i]) { ++i; continue; }
    std::size_t j = i;
    while (j + 1 < o.size() && mask[j + 1]) ++j;
    Climb c;
    c.first = i;
    c.last = j;
    c.start_s = o[i].t_s;
    c.end_s = o[j].t_s;
    c.gain_m = o[j].z_m - o[i].z_m;
    const double duration = c.end_s - c.start_s;
    c.rate_m_s = duration > 0 ? c.gain_m / duration : 0.0;
    if (duration >= options.min_duration_s && c.gain_m >= options.min_gain_m) climbs.push_back(c);
    i = j + 1;
  }
  return climbs;
}

RealFlightScore score_real_flight(const Track& track, const std::vector<Climb>& climbs,
                                  const std::vector<bool>& circling, const std::vector<double>& netto_m_s,
                                  const std::vector<CallAt>& calls, const RealFlightOptions& options) {
  const auto& o = track.observations;
  RealFlightScore s;
  double prev_end_s = -1e300;
  std::vector<double> leads;
  for (const auto& c : climbs) {
    ClimbCall cc;
    const double from = std::max(prev_end_s, c.start_s - options.lookback_s);
    double episode_start = NAN;  // of the "rising" run we are in, if any
    for (const auto& k : calls) {
      if (k.t_s <= from) continue;
      if (k.t_s > c.end_s) break;
      const bool rising = k.verdict == learning::Verdict::kRising;
      if (k.t_s < c.start_s) {
        episode_start = rising ? (std::isnan(episode_start) ? k.t_s : episode_start) : NAN;
        continue;
      }
      if (!std::isnan(episode_start)) {  // on when the climb starts
        cc = {true, c.start_s - episode_start};
        break;
      }
      if (rising) {  // first "rising" within the climb
        cc = {true, c.start_s - k.t_s};
        break;
      }
    }
    if (cc.called) {
      ++s.called;
      leads.push_back(cc.lead_s);
    }
    s.climbs.push_back(cc);
    prev_end_s = c.end_s;
  }
  if (!leads.empty()) {
    std::sort(leads.begin(), leads.end());
    s.median_lead_s = learning::percentile_sorted(leads, 50.0);
  }
  // Straight glide in sinking air, per observation interval; calls matched to the
  // observation they were made at (calls are made at observation times).
  std::vector<bool> sink(o.size(), false);
  for (std::size_t i = 0; i < o.size(); ++i)
    sink[i] = !circling[i] && std::isfinite(netto_m_s[i]) && netto_m_s[i] < options.sinking_netto_m_s;
  for (std::size_t i = 1; i < o.size(); ++i)
    if (sink[i]) s.sink_glide_hours += std::min(o[i].t_s - o[i - 1].t_s, 60.0) / 3600.0;
  std::vector<bool> in_climb(o.size(), false);
  for (const auto& c : climbs)
    for (std::size_t i = c.first; i <= c.last; ++i) in_climb[i] = true;
  std::size_t idx = 0, climbing_calls = 0, climbing_rising = 0;
  bool was_rising = false;
  for (const auto& k : calls) {
    while (idx + 1 < o.size() && o[idx].t_s < k.t_s) ++idx;
    const bool rising = k.verdict == learning::Verdict::kRising;
    if (rising && !was_rising && sink[idx]) ++s.rising_in_sink;
    if (in_climb[idx]) {
      ++climbing_calls;
      climbing_rising += rising;
    }
    was_rising = rising;
  }
  s.rising_in_sink_per_hour = s.sink_glide_hours > 0 ? static_cast<double>(s.rising_in_sink) / s.sink_glide_hours : 0.0;
  s.rising_fraction_in_climbs = climbing_calls ? static_cast<double>(climbing_rising) / static_cast<double>(climbing_calls) : 0.0;
  return s;
}

}  // namespace updraft::flightlog
