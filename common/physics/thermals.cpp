#include "physics/thermals.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "util/rng.h"

namespace updraft::physics {
namespace {

/// Allen's shape constants k1 ... k4 against the radius ratio r1/r2 (his Table 1).
struct Shape {
  double r1r2, k1, k2, k3, k4;
};
constexpr Shape kShapes[] = {
    {0.14, 1.5352, 2.5826, -0.0113, -0.1950}, {0.25, 1.5265, 3.6054, -0.0176, -0.1265},
    {0.36, 1.4866, 4.8356, -0.0320, -0.0818}, {0.47, 1.2042, 7.7904, 0.0848, -0.0445},
    {0.58, 0.8816, 13.9720, 0.3404, -0.0216}, {0.69, 0.7067, 23.9940, 0.5689, -0.0099},
    {0.80, 0.6189, 42.7965, 0.7157, -0.0033},
};

/// The row whose r1/r2 is nearest (Allen switches half-way between rows).
const Shape& shape_for(double r1r2) {
  for (std::size_t i = 0; i + 1 < std::size(kShapes); ++i) {
    if (r1r2 < 0.5 * (kShapes[i].r1r2 + kShapes[i + 1].r1r2)) return kShapes[i];
  }
  return kShapes[std::size(kShapes) - 1];
}

struct AllenMean {
  double r_bar_m;  ///< mean updraft radius
  double w_bar_m_s;  ///< mean updraft velocity
};

AllenMean allen_mean(const ThermalFieldConfig& c, double z_m) {
  const double zzi = std::clamp(z_m / c.layer_depth_m, 0.0, 1.0);
  const double cube = std::cbrt(zzi);
  return {0.102 * cube * (1.0 - 0.25 * zzi) * c.layer_depth_m, cube * (1.0 - 1.1 * zzi) * c.convective_velocity_m_s};
}

}  // namespace

ThermalField::ThermalField(ThermalFieldConfig config, std::vector<Updraft> updrafts)
    : config_(config), updrafts_(std::move(updrafts)) {
  if (!(config_.layer_depth_m > 0) || !(config_.area_m2 > 0) || !(config_.convective_velocity_m_s > 0)) {
    throw std::invalid_argument("thermal field: layer depth, area and w* must be positive");
  }
  if (config_.model == ThermalModel::kAllen) {
    // The largest mean radius over the layer is below 0.06 z_i; the updrafts must fit.
    const double r_max_m = 0.06 * config_.layer_depth_m;
    if (static_cast<double>(updrafts_.size()) * M_PI * r_max_m * r_max_m >= config_.area_m2) {
      throw std::invalid_argument("thermal field: the updrafts do not fit in the field's area");
    }
  }
}

ThermalField ThermalField::random(const ThermalFieldConfig& config, std::size_t count, double half_width_m,
                                  std::uint64_t seed) {
  Rng rng(derive_seed(seed, name_key("thermal_field")));
  std::vector<Updraft> ups(count);
  for (auto& u : ups) {
    u.x_m = rng.uniform(-half_width_m, half_width_m);
    u.y_m = rng.uniform(-half_width_m, half_width_m);
    if (config.model == ThermalModel::kAllen) {
      u.strength = rng.uniform(0.7, 1.3);
      u.radius = rng.uniform(0.7, 1.3);
    } else {
      u.strength = rng.uniform(1.0, 4.0);
      u.radius = rng.uniform(50.0, 150.0);
    }
  }
  // (Drawn after the updrafts, so that a field without bubbles or twins is the one it was.)
  if (config.bubble_period_s > 0.0)
    for (auto& u : ups) u.phase_s = rng.uniform(0.0, config.bubble_period_s);
  if (config.twin_spacing_radii > 0.0) {
    // Allen's radius is a gain on the mean radius, which is largest near mid-layer.
    const double r_bar_m = 0.102 * std::cbrt(0.5) * (1.0 - 0.125) * config.layer_depth_m;
    const std::size_t n = ups.size();
    for (std::size_t i = 0; i < n; ++i) {
      Updraft twin = ups[i];
      const double r_m = config.model == ThermalModel::kAllen ? r_bar_m * twin.radius : twin.radius;
      const double a = rng.uniform(0.0, 2.0 * M_PI);
      twin.x_m += config.twin_spacing_radii * r_m * std::sin(a);
      twin.y_m += config.twin_spacing_radii * r_m * std::cos(a);
      twin.strength *= rng.uniform(0.5, 1.0);
      ups.push_back(twin);
    }
  }
  return ThermalField(config, std::move(ups));
}

Updraft ThermalField::at_time(std::size_t i, double t_s) const {
  Updraft u = updrafts_.at(i);
  u.x_m += config_.wind_east_m_s * t_s;
  u.y_m += config_.wind_north_m_s * t_s;
  return u;
}

double ThermalField::bubble(const Updraft& u, double z_m, double t_s) const {
  if (!(config_.bubble_period_s > 0.0)) return 1.0;
  const double age = std::fmod(t_s + u.phase_s, config_.bubble_period_s);
  const double centre_m = config_.layer_depth_m * age / config_.bubble_period_s;
  const double off = std::abs(z_m - centre_m) / (0.5 * config_.bubble_depth_m);
  if (off >= 1.0) return 0.0;
  const double c = std::cos(0.5 * M_PI * off);
  return c * c;
}

double ThermalField::allen_outer_radius_m(double z_m) const { return std::max(10.0, allen_mean(config_, z_m).r_bar_m); }

double ThermalField::allen_centre_velocity_m_s(double z_m) const {
  const double r2 = allen_outer_radius_m(z_m);
  const double r1 = (r2 < 600.0 ? 0.0011 * r2 + 0.14 : 0.8) * r2;
  const double wt = allen_mean(config_, z_m).w_bar_m_s;
  return 3.0 * wt * (r2 * r2 * r2 - r2 * r2 * r1) / (r2 * r2 * r2 - r1 * r1 * r1);
}

double ThermalField::allen(double x_m, double y_m, double z_m, double t_s) const {
  if (updrafts_.empty()) return 0.0;
  // Allen's model takes the nearest updraft only.
  std::size_t nearest = 0;
  double dist_m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < updrafts_.size(); ++i) {
    const Updraft u = at_time(i, t_s);
    const double d = std::hypot(x_m - u.x_m, y_m - u.y_m);
    if (d < dist_m) {
      dist_m = d;
      nearest = i;
    }
  }
  const Updraft& up = updrafts_[nearest];
  const double zzi = z_m / config_.layer_depth_m;
  const AllenMean mean = allen_mean(config_, z_m);
  const double r2 = std::max(10.0, mean.r_bar_m * up.radius);  // at least 20 m across
  const double r1r2 = r2 < 600.0 ? 0.0011 * r2 + 0.14 : 0.8;
  const double r1 = r1r2 * r2;
  const double wt = mean.w_bar_m_s * up.strength;
  const double wc = 3.0 * wt * (r2 * r2 * r2 - r2 * r2 * r1) / (r2 * r2 * r2 - r1 * r1 * r1);
  const double rr2 = dist_m / r2;

  double ws = 0.0;  // normalised updraft shape, inside the convective layer only
  if (zzi < 1.0) {
    const Shape& k = shape_for(r1r2);
    ws = std::max(0.0, 1.0 / (1.0 + std::pow(k.k1 * std::abs(rr2 + k.k3), k.k2)) + k.k4 * rr2);
  }
  // Downdraft ring at the updraft's edge, in the upper half of the layer.
  double swd = 0.0;
  double wd = 0.0;
  if (zzi > 0.5 && zzi <= 0.9) {
    swd = 2.5 * (zzi - 0.5);
    const double ring = (dist_m > r1 && rr2 < 2.0) ? (M_PI / 6.0) * std::sin(M_PI * rr2) : 0.0;
    wd = std::min(0.0, swd * ring);
  }
  const double w2 = (ws * wc + wd * wt) * bubble(at_time(nearest, t_s), z_m, t_s);
  // Environmental sink: what the updrafts carry up comes down over the rest of the area (for
  // bubbles, what they carry on average: a band bubble_depth_m deep lifts at a time, half of
  // it on the mean of a cos^2).
  double we = 0.0;
  if (config_.environmental_sink && zzi < 1.0) {
    const double taken_m2 = static_cast<double>(updrafts_.size()) * M_PI * mean.r_bar_m * mean.r_bar_m;
    const double share = config_.bubble_period_s > 0.0 ? std::min(1.0, 0.5 * config_.bubble_depth_m / config_.layer_depth_m) : 1.0;
    we = std::min(0.0, -(taken_m2 * mean.w_bar_m_s * (1.0 - swd) * share) / (config_.area_m2 - taken_m2));
  }
  // Outside the core the updraft is stretched to blend into the sink.
  return dist_m > r1 && wc > 0.0 ? w2 * (1.0 - we / wc) + we : w2;
}

std::vector<ThermalField::View> ThermalField::views(double z_m, double t_s) const {
  std::vector<View> out;
  for (std::size_t i = 0; i < updrafts_.size(); ++i) {
    const Updraft u = at_time(i, t_s);
    const double radius_m =
        config_.model == ThermalModel::kAllen ? std::max(10.0, allen_mean(config_, z_m).r_bar_m * u.radius) : u.radius;
    out.push_back({u.x_m, u.y_m, radius_m, vertical_m_s(u.x_m, u.y_m, z_m, t_s)});
  }
  return out;
}

double ThermalField::vertical_m_s(double x_m, double y_m, double z_m, double t_s) const {
  if (config_.model == ThermalModel::kAllen) return allen(x_m, y_m, z_m, t_s);
  double w = 0.0;
  for (std::size_t i = 0; i < updrafts_.size(); ++i) {
    const Updraft u = at_time(i, t_s);
    const double q = (std::pow(x_m - u.x_m, 2) + std::pow(y_m - u.y_m, 2)) / (u.radius * u.radius);
    const double bell = u.strength * std::exp(-q) * bubble(u, z_m, t_s);
    w += config_.model == ThermalModel::kGedeon ? bell * (1.0 - q) : bell;
  }
  return w;
}

}  // namespace updraft::physics
