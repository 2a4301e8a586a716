#include "detection/kinematics.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "physics/atmosphere.h"
#include "util/error.h"
#include "util/units.h"
#include "physics/turn.h"

namespace updraft::detection {

double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

std::optional<Motion> Kinematics::update(const Observation& o) {
  if (!measured(o.m.airspeed_m_s) || !(o.m.airspeed_m_s > 0.0) || !measured(o.m.vertical_speed_m_s))
    throw InputError(fmt::format("observation at t = {} s: airspeed and vertical speed must be measured", o.t_s));
  if (!std::isfinite(o.x_m) || !std::isfinite(o.y_m) || !std::isfinite(o.z_m) || !std::isfinite(o.t_s))
    throw InputError(fmt::format("observation at t = {} s: time and position must be finite", o.t_s));
  if (last_ && (o.t_s <= last_->t_s || o.t_s - last_->t_s > options_.max_gap_s)) last_.reset();
  if (!last_) {
    last_ = o;
    last_track_rad_ = measured(o.track_rad) ? o.track_rad : 0.0;
    first_track_ = !measured(o.track_rad);
    return std::nullopt;
  }
  Motion m;
  m.t_s = o.t_s;
  m.dt_s = o.t_s - last_->t_s;
  const double dx = o.x_m - last_->x_m, dy = o.y_m - last_->y_m;
  if (measured(o.track_rad)) {
    m.track_rad = o.track_rad;
  } else {
    m.track_rad = (dx == 0.0 && dy == 0.0) ? last_track_rad_ : std::atan2(dx, dy);
  }
  // The track from positions is the chord's direction, half a step behind; the first
  // chord has no predecessor to turn from.
  m.turn_rate_rad_s = first_track_ ? 0.0 : wrap_pi(m.track_rad - last_track_rad_) / m.dt_s;
  first_track_ = false;
  const double v = o.m.airspeed_m_s;
  m.bank_rad = std::clamp(physics::bank_for_turn_rate_rad(v, m.turn_rate_rad_s), -options_.max_bank_rad,
                          options_.max_bank_rad);
  m.circling = std::abs(m.bank_rad) > options_.circling_bank_rad;
  m.te_climb_m_s = o.m.vertical_speed_m_s;
  if (!o.te_compensated) m.te_climb_m_s += (v * v - last_->m.airspeed_m_s * last_->m.airspeed_m_s) / (2.0 * kGravity_m_s2 * m.dt_s);
  const double sigma = physics::IsaAtmosphere::density_kg_m3(std::clamp(o.z_m, 0.0, physics::IsaAtmosphere::kMaxAltitude_m)) /
                       physics::IsaAtmosphere::kSeaLevelDensity_kg_m3;
  m.density_ratio = sigma;
  m.polar_sink_m_s = polar_.sink_m_s(v, m.bank_rad, sigma);
  m.netto_m_s = m.te_climb_m_s + m.polar_sink_m_s;
  last_track_rad_ = m.track_rad;
  last_ = o;
  return m;
}

}  // namespace updraft::detection
