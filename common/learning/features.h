#pragma once
/// Input features of the network: which flight parameters, and how many consecutive
/// samples of each (the window). Paper preset: 8 parameters x 8 samples = 64 inputs.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "physics/sensors.h"

namespace updraft::learning {

/// Numeric values match updraft.config.Feature in idl/experiment.proto.
enum class Feature {
  kAirspeed = 1,
  kHorizontalAirspeed = 2,
  kGroundSpeed = 3,
  kVerticalSpeed = 4,
  kAngleOfAttack = 5,
  kLiftToDrag = 6,
  kGlideAngle = 7,
  kFlightPathAngle = 8,
};

/// Short name with unit, for tables and logs ("vertical_speed_m_s").
std::string feature_name(Feature f);
double feature_value(const physics::FlightMeasurement& m, Feature f);
/// The member of a measurement that holds feature `f`.
double physics::FlightMeasurement::*feature_member(Feature f);

/// The longest window of samples a network may read (an experiment's and a model file's bound).
constexpr unsigned kMaxWindow = 1024;

struct FeatureSpec {
  std::vector<Feature> features;  ///< each at most once
  unsigned window = 1;            ///< 1 ... kMaxWindow

  std::size_t input_count() const { return features.size() * window; }
  bool operator==(const FeatureSpec& o) const { return features == o.features && window == o.window; }
};

/// Writes the input vector of one window of measurements (oldest first) into `out`,
/// sample-major: out[k * F + f] is feature f of sample k.
void fill_inputs(const FeatureSpec& spec, const physics::FlightMeasurement* window_samples,
                 Eigen::Ref<Eigen::VectorXd> out);

}  // namespace updraft::learning
