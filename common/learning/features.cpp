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

void fill_inputs(const FeatureSpec& spec, const physics::FlightMeasurement* window_samples,
                 Eigen::Ref<Eigen::VectorXd> out) {
  const std::size_t f_count = spec.features.size();
  for (unsigned k = 0; k < spec.window; ++k) {
    for (std::size_t f = 0; f < f_count; ++f) {
      out(static_cast<Eigen::Index>(k * f_count + f)) = feature_value(window_samples[k], spec.features[f]);
    }
  }
}

}  // namespace updraft::learning
