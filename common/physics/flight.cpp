#include "physics/flight.h"

#include <cmath>
#include <stdexcept>

#include "util/units.h"
#include "physics/turn.h"

namespace updraft::physics {

RouteFlight::RouteFlight(const Aircraft& aircraft, double alpha_rad, std::vector<RouteLeg> route, FlightPose start)
    : aircraft_(aircraft), alpha_rad_(alpha_rad), route_(std::move(route)), pose_(start) {
  for (const auto& leg : route_) {
    if (leg.kind == RouteLeg::Kind::kStraight && !(leg.length_m > 0)) throw std::invalid_argument("route: a straight leg needs a length > 0");
    if (leg.kind == RouteLeg::Kind::kCircle && (!(leg.turns > 0) || leg.bank_rad == 0.0)) {
      throw std::invalid_argument("route: a circle needs turns > 0 and a bank angle");
    }
  }
  if (!route_.empty() && route_[0].kind == RouteLeg::Kind::kStraight) pose_.heading_rad = route_[0].heading_rad;
}

GlideState RouteFlight::step(double dt_s, const AirAt& air) {
  const RouteLeg* leg = finished() ? nullptr : &route_[leg_];
  const bool circling = leg && leg->kind == RouteLeg::Kind::kCircle;
  pose_.bank_rad = circling ? leg->bank_rad : 0.0;
  if (leg && !circling) pose_.heading_rad = leg->heading_rad;
  // Wind along and across the current track.
  const double east = std::sin(pose_.heading_rad);
  const double north = std::cos(pose_.heading_rad);
  const double along = air.wind_east_m_s * east + air.wind_north_m_s * north;
  GlideState s = steady_turn(aircraft_, alpha_rad_, pose_.bank_rad, {air.vertical_m_s, along}, pose_.z_m);
  // Move: through the air on the heading, plus the whole wind.
  pose_.x_m += (s.horizontal_airspeed_m_s * east + air.wind_east_m_s) * dt_s;
  pose_.y_m += (s.horizontal_airspeed_m_s * north + air.wind_north_m_s) * dt_s;
  pose_.z_m += s.vertical_speed_m_s * dt_s;
  pose_.t_s += dt_s;
  if (leg) {
    if (circling) {
      // Rate of turn g tan(bank) / V_H (coordinated turn).
      const double turn = turn_rate_rad_s(s.horizontal_airspeed_m_s, pose_.bank_rad) * dt_s;
      pose_.heading_rad = std::remainder(pose_.heading_rad + turn, 2.0 * M_PI);
      leg_done_ += std::abs(turn);
      if (leg_done_ >= 2.0 * M_PI * leg->turns) {
        ++leg_;
        leg_done_ = 0.0;
      }
    } else {
      leg_done_ += s.horizontal_airspeed_m_s * dt_s;
      if (leg_done_ >= leg->length_m) {
        ++leg_;
        leg_done_ = 0.0;
      }
    }
  }
  return s;
}

}  // namespace updraft::physics
