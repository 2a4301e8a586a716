#include "detection/sink_polar.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <vector>

#include "util/error.h"

namespace updraft::detection {

namespace {

void check_physical(double a, double b, double c, const std::string& what) {
  if (!(a > 0.0) || !std::isfinite(b) || !std::isfinite(c))
    throw InputError(fmt::format("{}: the sink polar must open upward (a = {:.4g} s/m, allowed > 0)", what, a));
  const double v_min = -b / (2.0 * a);
  const double s_min = c - b * b / (4.0 * a);
  if (!(v_min > 0.0) || !(s_min > 0.0))
    throw InputError(fmt::format(
        "{}: minimum sink {:.3g} m/s at {:.3g} m/s is not physical (both must be > 0)", what, s_min, v_min));
}

}  // namespace

SinkPolar SinkPolar::parse(const std::string& text, const std::string& what) {
  std::array<PolarPoint, 3> points;
  std::size_t n = 0, at = 0;
  const auto fail = [&](const std::string& why) {
    return InputError(fmt::format("{} '{}': {}; expected three AIRSPEED_KMH:SINK_M_S points, comma-separated", what, text, why));
  };
  while (at <= text.size()) {
    const auto comma = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, comma - at);
    const auto colon = item.find(':');
    double kmh = 0, sink = 0;
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no colon");
      std::size_t used = 0;
      kmh = std::stod(item.substr(0, colon), &used);
      if (used != colon) throw std::invalid_argument("trailing text");
      const std::string rest = item.substr(colon + 1);
      sink = std::stod(rest, &used);
      if (used != rest.size()) throw std::invalid_argument("trailing text");
    } catch (const std::logic_error&) {
      throw fail(fmt::format("'{}' is not AIRSPEED_KMH:SINK_M_S", item));
    }
    if (n == 3) throw fail("more than three points");
    points[n++] = {kmh / 3.6, sink};
    at = comma + 1;
  }
  if (n != 3) throw fail(fmt::format("{} points", n));
  return from_points(points, what);
}

SinkPolar SinkPolar::from_points(const std::array<PolarPoint, 3>& p, const std::string& what) {
  for (const auto& q : p)
    if (!(q.airspeed_m_s > 0.0) || !std::isfinite(q.sink_m_s) || !std::isfinite(q.airspeed_m_s))
      throw InputError(fmt::format("{}: point ({}, {}) must have a finite airspeed > 0 m/s and a finite sink", what,
                                   q.airspeed_m_s, q.sink_m_s));
  Eigen::Matrix3d m;
  Eigen::Vector3d s;
  for (int i = 0; i < 3; ++i) {
    const double v = p[static_cast<std::size_t>(i)].airspeed_m_s;
    m.row(i) << v * v, v, 1.0;
    s(i) = p[static_cast<std::size_t>(i)].sink_m_s;
  }
  if (p[0].airspeed_m_s == p[1].airspeed_m_s || p[1].airspeed_m_s == p[2].airspeed_m_s ||
      p[0].airspeed_m_s == p[2].airspeed_m_s)
    throw InputError(fmt::format("{}: the three airspeeds must differ", what));
  const Eigen::Vector3d k = m.fullPivLu().solve(s);
  check_physical(k(0), k(1), k(2), what);
  return SinkPolar(k(0), k(1), k(2));
}

SinkPolar SinkPolar::from_aircraft(const physics::Aircraft& aircraft) {
  std::vector<std::array<double, 2>> points;
  const double lo = aircraft.min_alpha_rad(), hi = aircraft.max_alpha_rad();
  constexpr int kSteps = 200;
  // Up to the stall only: past the lift maximum the polar turns back on itself.
  double stall_alpha = lo, cl_max = -1e9;
  for (int i = 0; i <= kSteps; ++i) {
    const double alpha = lo + (hi - lo) * i / kSteps;
    if (aircraft.covers(alpha) && aircraft.lift_coefficient(alpha) > cl_max) {
      cl_max = aircraft.lift_coefficient(alpha);
      stall_alpha = alpha;
    }
  }
  for (int i = 0; i <= kSteps; ++i) {
    const double alpha = lo + (hi - lo) * i / kSteps;
    if (alpha > stall_alpha) break;
    if (!aircraft.covers(alpha) || !(aircraft.lift_coefficient(alpha) > 0.05)) continue;
    try {
      const auto g = physics::steady_glide(aircraft, alpha, {}, 0.0);
      points.push_back({g.airspeed_m_s, g.sink_rate_m_s});
    } catch (const std::domain_error&) {
    }
  }
  // A quadratic cannot follow the whole polar; fit the speeds a glider flies, from the
  // stall to twice the minimum-sink speed.
  if (points.empty()) throw InputError(fmt::format("aircraft {}: no steady glide for a sink polar", aircraft.name));
  const auto min_sink = *std::min_element(points.begin(), points.end(),
                                          [](const auto& a, const auto& b) { return a[1] < b[1]; });
  points.erase(std::remove_if(points.begin(), points.end(), [&](const auto& p) { return p[0] > 2.0 * min_sink[0]; }),
               points.end());
  if (points.size() < 3) throw InputError(fmt::format("aircraft {}: too few steady glides for a sink polar", aircraft.name));
  Eigen::MatrixXd m(static_cast<Eigen::Index>(points.size()), 3);
  Eigen::VectorXd s(static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double v = points[i][0];
    m.row(static_cast<Eigen::Index>(i)) << v * v, v, 1.0;
    s(static_cast<Eigen::Index>(i)) = points[i][1];
  }
  const Eigen::Vector3d k = m.colPivHouseholderQr().solve(s);
  check_physical(k(0), k(1), k(2), "aircraft " + aircraft.name);
  return SinkPolar(k(0), k(1), k(2));
}

double SinkPolar::sink_m_s(double airspeed_m_s, double bank_rad, double density_ratio) const {
  const double n = 1.0 / std::cos(bank_rad);
  const double root_sigma = std::sqrt(density_ratio);
  return std::pow(n, 1.5) * sink_m_s(airspeed_m_s * root_sigma / std::sqrt(n)) / root_sigma;
}

double SinkPolar::min_sink_m_s() const { return c_ - b_ * b_ / (4.0 * a_); }

}  // namespace updraft::detection
