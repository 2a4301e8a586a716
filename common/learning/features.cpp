#include "learning/features.h"

#include <stdexcept>

namespace updraft::learning {

std::string feature_name(Feature f) {
  switch (f) {
    case Feature::kAirspeed: return "airspeed_m_s";
    case Feature::kHorizontalAirspeed: return "horizontal_airspeed_m_s";
    case Feature::kGroundSpeed: return "ground_speed_m_s";
    case Feature::kVerticalSpeed: return "vertical_speed_m_s";
    case Feature::kAngleOfAttack: return "alpha_rad";
    case Feature::kLiftToDrag: return "lift_to_drag";
    case Feature::kGlideAngle: return "glide_angle_rad";
    case Feature::kFlightPathAngle: return "flight_path_angle_rad";
  }
  throw std::invalid_argument("unknown feature");
}

double feature_value(const physics::FlightMeasurement& m, Feature f) {
  switch (f) {
    case Feature::kAirspeed: return m.airspeed_m_s;
    case Feature::kHorizontalAirspeed: return m.horizontal_airspeed_m_s;
    case Feature::kGroundSpeed: return m.ground_speed_m_s;
    case Feature::kVerticalSpeed: return m.vertical_speed_m_s;
    case Feature::kAngleOfAttack: return m.alpha_rad;
    case Feature::kLiftToDrag: return m.lift_to_drag;
    case Feature::kGlideAngle: return m.glide_angle_rad;
    case Feature::kFlightPathAngle: return m.flight_path_angle_rad;
  }
  throw std::invalid_argument("unknown feature");
}

double physics::FlightMeasurement::*feature_member(Feature f) {
  using M = physics::FlightMeasurement;
  switch (f) {
    case Feature::kAirspeed: return &M::airspeed_m_s;
    case Feature::kHorizontalAirspeed: return &M::horizontal_airspeed_m_s;
    case Feature::kGroundSpeed: return &M::ground_speed_m_s;
    case Feature::kVerticalSpeed: return &M::vertical_speed_m_s;
    case Feature::kAngleOfAttack: return &M::alpha_rad;
    case Feature::kLiftToDrag: return &M::lift_to_drag;
    case Feature::kGlideAngle: return &M::glide_angle_rad;
    case Feature::kFlightPathAngle: return &M::flight_path_angle_rad;
  }
  throw std::invalid_argument("unknown feature");
}

void fill_inputs(const FeatureSpec& spec, const physics::FlightMeasurement* window_samples,
                 Eigen::Ref<Eigen::VectorXd> out) {
  const std::size_t f_count = spec.features.size();
  for (std::size_t f = 0; f < f_count; ++f) {
    const auto member = feature_member(spec.features[f]);
    for (unsigned k = 0; k < spec.window; ++k) out(static_cast<Eigen::Index>(k * f_count + f)) = window_samples[k].*member;
  }
}

}  // namespace updraft::learning
