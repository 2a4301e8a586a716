#include "simulation/live.h"

#include "util/units.h"

namespace updraft::simulation {

physics::ThermalField make_thermal_field(const experiment::ExperimentSpec& spec) { return make_thermal_field(spec, spec.proto.live().seed()); }

physics::ThermalField make_thermal_field(const experiment::ExperimentSpec& spec, std::uint64_t seed) {
  const auto& live = spec.proto.live();
  physics::ThermalFieldConfig c;
  c.model = live.thermal_model() == config::Live::GAUSSIAN ? physics::ThermalModel::kGaussian
            : live.thermal_model() == config::Live::GEDEON ? physics::ThermalModel::kGedeon
                                                           : physics::ThermalModel::kAllen;
  c.convective_velocity_m_s = live.convective_velocity_m_s();
  c.layer_depth_m = live.layer_depth_m();
  const double side_m = 2.0 * live.field_half_width_m();
  c.area_m2 = side_m * side_m;
  c.wind_east_m_s = live.wind_east_m_s();
  c.wind_north_m_s = live.wind_north_m_s();
  c.bubble_period_s = live.bubble_period_s();
  c.bubble_depth_m = live.bubble_depth_m();
  c.twin_spacing_radii = live.twin_spacing_radii();
  if (live.thermal_size() == 0) {
    return physics::ThermalField::random(c, live.random_thermals(), live.field_half_width_m(), seed);
  }
  std::vector<physics::Updraft> ups;
  for (const auto& t : live.thermal()) ups.push_back({t.x_m(), t.y_m(), t.strength(), t.radius()});
  return physics::ThermalField(c, std::move(ups));
}

std::vector<physics::RouteLeg> make_route(const experiment::ExperimentSpec& spec) {
  std::vector<physics::RouteLeg> route;
  for (const auto& leg : spec.proto.live().route()) {
    physics::RouteLeg r;
    if (leg.bank_deg() == 0.0) {
      r.kind = physics::RouteLeg::Kind::kStraight;
      r.heading_rad = deg_to_rad(leg.heading_deg());
      r.length_m = leg.length_m();
    } else {
      r.kind = physics::RouteLeg::Kind::kCircle;
      r.bank_rad = deg_to_rad(leg.bank_deg());
      r.turns = leg.turns();
    }
    route.push_back(r);
  }
  return route;
}

}  // namespace updraft::simulation
