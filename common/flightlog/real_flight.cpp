#include "flightlog/real_flight.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "detection/kinematics.h"

namespace updraft::flightlog {

namespace {
constexpr double kEarthRadius_m = 6371000.0;
}

Track track_of(const Flight& flight) {
  Track t;
  const auto& first = flight.fixes.front();
  const double lat0 = deg_to_rad(first.latitude_deg), lon0 = deg_to_rad(first.longitude_deg);
  bool no_tas = false, no_vat = false, no_gsp = false;
  std::size_t repeated = 0, invalid = 0;
  std::optional<detection::Observation> prev;
  for (std::size_t i = 0; i < flight.fixes.size(); ++i) {
    const auto& f = flight.fixes[i];
    if (!f.valid_3d) {  // 'V': no valid GNSS fix
      ++invalid;
      continue;
    }
    if (!t.utc_us.empty() && f.utc_us <= t.utc_us.back()) {  // a repeated or out-of-order B record
      ++repeated;
      continue;
    }
    detection::Observation o;
    o.t_s = static_cast<double>(f.utc_us - first.utc_us) * 1e-6;
    o.x_m = kEarthRadius_m * std::cos(lat0) * (deg_to_rad(f.longitude_deg) - lon0);
    o.y_m = kEarthRadius_m * (deg_to_rad(f.latitude_deg) - lat0);
    o.z_m = f.pressure_altitude_m;
    o.track_rad = true_track_rad(flight, f);
    double gs = ground_speed_m_s(flight, f);
    double vz = te_vario_m_s(flight, f);
    o.te_compensated = std::isfinite(vz);
    if (prev && (!std::isfinite(gs) || !std::isfinite(vz))) {
      const auto& p = *prev;
      const double dt = o.t_s - p.t_s;
      if (dt > 0) {
        if (!std::isfinite(gs)) { gs = std::hypot(o.x_m - p.x_m, o.y_m - p.y_m) / dt; no_gsp = true; }
        if (!std::isfinite(vz)) { vz = (o.z_m - p.z_m) / dt; no_vat = true; }
      }
    }
    prev = o;  // the raw position, for the rates of the next fix
    double tas = true_airspeed_m_s(flight, f);
    if (!std::isfinite(tas)) {
      // Ground speed stands in for airspeed, but its changes are the wind's as much as the
      // aircraft's: no total-energy correction from it.
      tas = gs;
      no_tas = true;
      o.te_compensated = true;
    }
    o.m.airspeed_m_s = tas;
    o.m.ground_speed_m_s = gs;
    o.m.vertical_speed_m_s = vz;
    o.m.horizontal_airspeed_m_s = std::isfinite(tas) && std::isfinite(vz) && std::abs(vz) < tas
                                      ? std::sqrt(tas * tas - vz * vz) : detection::kNotMeasured;
    o.m.flight_path_angle_rad = std::isfinite(vz) && std::isfinite(gs) ? std::atan2(vz, gs) : detection::kNotMeasured;
    o.m.alpha_rad = o.m.lift_to_drag = o.m.glide_angle_rad = detection::kNotMeasured;
    // A fix without a rate yet (the first, or a log lacking TAS/GSP/VAT) is skipped.
    if (!std::isfinite(o.m.airspeed_m_s) || !(o.m.airspeed_m_s > 0.0) || !std::isfinite(o.m.vertical_speed_m_s)) continue;
    t.observations.push_back(o);
    t.utc_us.push_back(f.utc_us);
  }
  if (invalid) t.notes.push_back(fmt::format("{} fixes without a valid GNSS position (validity V) left out", invalid));
  if (repeated) t.notes.push_back(fmt::format("{} fixes repeating or going back in time left out", repeated));
  if (no_tas)
    t.notes.push_back("no true airspeed (TAS): ground speed stands in for it (no wind correction, no total-energy "
                      "correction from its changes)");
  if (no_vat) t.notes.push_back("no total-energy variometer (VAT): the climb from altitude differences stands in");
  if (no_gsp) t.notes.push_back("no ground speed (GSP): from successive positions");
  t.notes.push_back("no angle of attack, L/D or glide angle: detectors that use them run without (neuron: set to their training mean)");
  return t;
}

std::vector<bool> circling_mask(const Track& track, const ClimbOptions& options) {
  const auto& o = track.observations;
  const std::size_t n = o.size();
  std::vector<double> turn(n, 0.0);  // track change since the previous observation
  for (std::size_t i = 1; i < n; ++i) {
    const double a = std::isfinite(o[i].track_rad) ? o[i].track_rad : std::atan2(o[i].x_m - o[i - 1].x_m, o[i].y_m - o[i - 1].y_m);
    const double b = std::isfinite(o[i - 1].track_rad) ? o[i - 1].track_rad
                     : i >= 2 ? std::atan2(o[i - 1].x_m - o[i - 2].x_m, o[i - 1].y_m - o[i - 2].y_m) : a;
    turn[i] = detection::wrap_pi(a - b);
  }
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
