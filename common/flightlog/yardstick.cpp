#include "flightlog/yardstick.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

namespace updraft::flightlog {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Sample {
  double t_s, latitude_deg, longitude_deg, pressure_m, gnss_m;
};

}  // namespace

YardstickTrack yardstick_track(const Flight& flight) {
  YardstickTrack out;
  // Every B record in time order, on the clock of the first (repeats and steps back left out).
  std::vector<Sample> f;
  for (const auto& x : flight.fixes) {
    const double t = static_cast<double>(x.utc_us - flight.fixes.front().utc_us) * 1e-6;
    if (!f.empty() && t <= f.back().t_s) continue;
    f.push_back({t, x.latitude_deg, x.longitude_deg, x.pressure_altitude_m, x.gnss_altitude_m});
  }
  if (f.size() < 10) return out;
  out.scored = true;
  const std::size_t n = f.size();
  std::size_t zero = 0;
  for (const auto& x : f) zero += x.pressure_m == 0.0;
  const bool gnss = static_cast<double>(zero) > 0.5 * static_cast<double>(n);
  std::vector<double> alt(n), t(n);
  for (std::size_t i = 0; i < n; ++i) {
    alt[i] = gnss ? f[i].gnss_m : f[i].pressure_m;
    t[i] = f[i].t_s;
  }
  // Headings between successive fixes (none where they are within a metre), their turn summed.
  std::vector<std::optional<double>> heading(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double dx = (f[i + 1].longitude_deg - f[i].longitude_deg) * 111320.0 * std::cos(f[i].latitude_deg * kPi / 180.0);
    const double dy = (f[i + 1].latitude_deg - f[i].latitude_deg) * 110540.0;
    if (std::hypot(dx, dy) > 1.0) heading[i] = std::atan2(dx, dy);
  }
  std::vector<double> turn(n - 1, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    double d = 0.0;
    if (heading[i] && heading[i - 1]) {
      d = std::fmod(*heading[i] - *heading[i - 1] + kPi, 2.0 * kPi);
      if (d < 0) d += 2.0 * kPi;
      d -= kPi;
    }
    turn[i] = turn[i - 1] + d;
  }
  // Circling: 300 deg of turn within 40 s marks all the fixes of that stretch.
  std::vector<bool> circling(n, false);
  for (std::size_t i = 0, j = 0; i + 1 < n; ++i) {
    while (j + 2 < n && t[j] - t[i] < 40.0) ++j;
    if (std::abs(turn[j] - turn[i]) >= 300.0 * kPi / 180.0)
      for (std::size_t k = i; k <= j; ++k) circling[k] = true;
  }
  std::vector<std::pair<double, double>> thermals;
  for (std::size_t i = 0; i < n;) {
    if (!circling[i]) { ++i; continue; }
    std::size_t k = i;
    while (k + 1 < n && circling[k + 1]) ++k;
    const double top = *std::max_element(alt.begin() + static_cast<std::ptrdiff_t>(i),
                                         alt.begin() + static_cast<std::ptrdiff_t>(std::min(n, k + 2)));
    if (t[k] - t[i] >= 40.0 && top - alt[i] >= 50.0) thermals.emplace_back(t[i], t[k]);
    i = k + 1;
  }
  out.thermals = std::move(thermals);
  // Straight flight: 30 s or more from any circling fix, with a 60-s centred rate of height.
  std::vector<double> circling_t;
  for (std::size_t i = 0; i < n; ++i)
    if (circling[i]) circling_t.push_back(t[i]);
  const auto near_circling = [&](double x) {
    const auto it = std::lower_bound(circling_t.begin(), circling_t.end(), x - 30.0);
    return it != circling_t.end() && *it <= x + 30.0;
  };
  std::vector<std::optional<double>> rate(n);
  for (std::size_t i = 0, j0 = 0, j1 = 0; i < n; ++i) {
    while (t[j0] < t[i] - 30.0) ++j0;
    while (j1 + 1 < n && t[j1 + 1] <= t[i] + 30.0) ++j1;
    if (t[j1] - t[j0] >= 40.0) rate[i] = (alt[j1] - alt[j0]) / (t[j1] - t[j0]);
  }
  std::vector<std::size_t> straight;
  for (std::size_t i = 0; i < n; ++i)
    if (!near_circling(t[i]) && rate[i]) straight.push_back(i);
  if (straight.empty()) return out;
  std::vector<double> rates;
  for (const auto i : straight) rates.push_back(*rate[i]);
  std::sort(rates.begin(), rates.end());
  const double median = rates[rates.size() / 2];
  std::vector<double> steps;
  for (std::size_t i = 1; i < n; ++i) steps.push_back(t[i] - t[i - 1]);
  std::sort(steps.begin(), steps.end());
  out.step_s = steps.empty() ? 1.0 : steps[steps.size() / 2];
  std::size_t sinking_fixes = 0;
  for (const auto i : straight)
    if (*rate[i] <= median - 0.3) {
      out.sinking.insert(std::lround(t[i]));
      ++sinking_fixes;
    }
  out.sinking_hours = static_cast<double>(sinking_fixes) * out.step_s / 3600.0;
  return out;
}

YardstickScore yardstick_score(const YardstickTrack& track, const std::vector<CallAt>& calls) {
  YardstickScore out;
  std::vector<double> rising_t;  // in time order
  for (const auto& c : calls)
    if (c.verdict == learning::Verdict::kRising) rising_t.push_back(c.t_s);
  out.rising_share = calls.empty() ? 0.0 : static_cast<double>(rising_t.size()) / static_cast<double>(calls.size());
  if (!track.scored) return out;
  out.thermals = track.thermals.size();
  for (const auto& thermal : track.thermals) {
    const double s = thermal.first;
    const auto it = std::lower_bound(rising_t.begin(), rising_t.end(), s - 60.0);
    if (it == rising_t.end() || *it > s + 30.0) continue;
    ++out.called;
    out.late_sum_s += std::max(0.0, *it - s);
  }
  out.sinking_hours = track.sinking_hours;
  bool was = false;
  std::size_t rising_sinking = 0;
  for (const auto& c : calls) {
    const bool rising = c.verdict == learning::Verdict::kRising;
    const bool sinking = rising && track.sinking.count(std::lround(c.t_s));
    if (sinking && !was) ++out.false_starts;
    rising_sinking += sinking;
    was = rising;
  }
  out.rising_sinking_hours = static_cast<double>(rising_sinking) * track.step_s / 3600.0;
  return out;
}

YardstickScore yardstick_score(const Flight& flight, const std::vector<CallAt>& calls) {
  return yardstick_score(yardstick_track(flight), calls);
}

}  // namespace updraft::flightlog
