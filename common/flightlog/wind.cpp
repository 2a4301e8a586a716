#include "flightlog/wind.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <deque>

#include "detection/kinematics.h"
#include "util/median.h"

namespace updraft::flightlog {

namespace {

struct Chord {
  double t_s, east_m_s, north_m_s;
};

/// Kasa's circle through the velocities: u^2 + v^2 + D u + E v + F = 0 by least squares.
bool fit_circle(const std::vector<Chord>& c, const CirclingWindOptions& o, CircleWind* out) {
  const auto n = static_cast<Eigen::Index>(c.size());
  Eigen::MatrixXd a(n, 3);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& k = c[static_cast<std::size_t>(i)];
    a.row(i) << k.east_m_s, k.north_m_s, 1.0;
    b(i) = -(k.east_m_s * k.east_m_s + k.north_m_s * k.north_m_s);
  }
  const Eigen::Vector3d s = a.colPivHouseholderQr().solve(b);
  const double cx = -s(0) / 2.0, cy = -s(1) / 2.0;
  const double r2 = cx * cx + cy * cy - s(2);
  if (!std::isfinite(r2) || !(r2 > 0.0)) return false;
  const double r = std::sqrt(r2);
  double sq = 0.0;
  std::vector<double> angle;
  for (const auto& k : c) {
    const double d = std::hypot(k.east_m_s - cx, k.north_m_s - cy) - r;
    sq += d * d;
    angle.push_back(std::atan2(k.east_m_s - cx, k.north_m_s - cy));
  }
  // Coverage: the turn less its widest gap between the chords' directions about the centre.
  std::sort(angle.begin(), angle.end());
  double widest = angle.front() + 2.0 * M_PI - angle.back();
  for (std::size_t i = 1; i < angle.size(); ++i) widest = std::max(widest, angle[i] - angle[i - 1]);
  const double residual = std::sqrt(sq / static_cast<double>(c.size()));
  if (r < o.min_airspeed_m_s || r > o.max_airspeed_m_s || std::hypot(cx, cy) > o.max_wind_fraction * r ||
      residual > o.max_residual_fraction * r || 2.0 * M_PI - widest < o.min_coverage_rad)
    return false;
  out->start_s = c.front().t_s;
  out->end_s = c.back().t_s;
  out->east_m_s = cx;
  out->north_m_s = cy;
  out->airspeed_m_s = r;
  out->residual_m_s = residual;
  out->points = c.size();
  return true;
}


}  // namespace

std::vector<CircleWind> circling_wind(const std::vector<double>& t_s, const std::vector<double>& x_m,
                                      const std::vector<double>& y_m, const std::vector<bool>& circling,
                                      const CirclingWindOptions& options) {
  std::vector<CircleWind> out;
  std::vector<Chord> chords;
  std::deque<std::pair<double, double>> recent;  // (time, turn) of the chords of the last few seconds
  double turned = 0.0, last_direction = 0.0;
  const auto restart = [&] {
    chords.clear();
    recent.clear();
    turned = 0.0;
  };
  for (std::size_t i = 0; i + 1 < t_s.size(); ++i) {
    const double dt = t_s[i + 1] - t_s[i];
    if (!circling[i] || !circling[i + 1] || !(dt > 0.0) || dt > options.max_gap_s) {
      restart();
      continue;
    }
    const Chord c{t_s[i + 1], (x_m[i + 1] - x_m[i]) / dt, (y_m[i + 1] - y_m[i]) / dt};
    if (std::hypot(c.east_m_s, c.north_m_s) < 0.5) continue;  // standing still: no direction
    const double direction = std::atan2(c.east_m_s, c.north_m_s);
    if (!chords.empty()) {
      double d = detection::wrap_pi(direction - last_direction);
      // Fixes far apart turn a chord by more than 120 deg, and the wind can push one past
      // 180: taken as turning on the way the circle turns.
      if (turned != 0.0 && (d > 0) != (turned > 0) && std::abs(d) > 2.0 * M_PI / 3.0) d += std::copysign(2.0 * M_PI, turned);
      turned += d;
      recent.emplace_back(c.t_s, d);
      while (recent.size() > 1 && recent.front().first <= c.t_s - options.turn_check_s) recent.pop_front();
      // Chords that turn too little over the last few seconds (fixes quantised to 0.001' make
      // single chords' directions jump), or the other way, are not on the circle: start
      // afresh from this one (the straight flight into and out of a thermal, a reversal).
      double sum = 0.0;
      for (const auto& [t, turn] : recent) sum += turn;
      const double span = c.t_s - chords[chords.size() - recent.size()].t_s;  // recent's turns began at that chord
      if (span >= options.turn_check_s - 1e-9 &&
          (std::abs(sum) < options.min_turn_rate_rad_s * span || (sum > 0) != (turned > 0))) {
        restart();
      }
    }
    last_direction = direction;
    chords.push_back(c);
    if (std::abs(turned) >= 2.0 * M_PI && chords.size() >= options.min_points) {
      CircleWind w;
      if (fit_circle(chords, options, &w)) out.push_back(w);
      restart();
    }
  }
  return out;
}

WindSeries::At WindSeries::at(double t_s) const {
  At a;
  if (circles_.empty()) return a;
  a.known = true;
  std::vector<double> east, north;
  for (auto it = circles_.rbegin(); it != circles_.rend() && east.size() < 5; ++it) {
    if (it->end_s > t_s) continue;
    if (it->end_s < t_s - 3600.0) break;
    east.push_back(it->east_m_s);
    north.push_back(it->north_m_s);
  }
  if (east.empty() && circles_.front().end_s > t_s) {
    // Before the first circle: the first (up to) five circles'.
    for (std::size_t i = 0; i < circles_.size() && i < 5; ++i) {
      east.push_back(circles_[i].east_m_s);
      north.push_back(circles_[i].north_m_s);
    }
    a.from_later = true;
  } else if (east.empty()) {
    // An hour past the last circle: still the last one's.
    east.push_back(circles_.back().east_m_s);
    north.push_back(circles_.back().north_m_s);
  }
  a.east_m_s = median(east);
  a.north_m_s = median(north);
  return a;
}

WindSeries::At WindSeries::overall() const {
  At a;
  if (circles_.empty()) return a;
  std::vector<double> east, north;
  for (const auto& c : circles_) {
    east.push_back(c.east_m_s);
    north.push_back(c.north_m_s);
  }
  a.known = true;
  a.east_m_s = median(east);
  a.north_m_s = median(north);
  return a;
}

}  // namespace updraft::flightlog
