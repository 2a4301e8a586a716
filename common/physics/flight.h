#pragma once
/// A glider flying a route on a simulation clock: straight legs on a heading, and circling
/// at a bank angle (the sink rate rising with bank, see steady_turn). Quasi-steady: at each
/// step the aircraft is in steady flight at its angle of attack in the air it is in.
/// Positions in metres east (x) and north (y), heading clockwise from north.

#include <vector>

#include "physics/glide.h"

namespace updraft::physics {

struct RouteLeg {
  enum class Kind { kStraight, kCircle };
  Kind kind = Kind::kStraight;
  double heading_rad = 0.0;  ///< straight: the heading flown
  double length_m = 0.0;     ///< straight: distance through the air
  double bank_rad = 0.0;     ///< circle: positive = right turn
  double turns = 1.0;        ///< circle: full turns
};

struct FlightPose {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  double heading_rad = 0.0;
  double bank_rad = 0.0;
};

/// Air at the aircraft as the atmosphere reports it.
struct AirAt {
  double vertical_m_s = 0.0;
  double wind_east_m_s = 0.0;
  double wind_north_m_s = 0.0;
};

class RouteFlight {
 public:
  RouteFlight(const Aircraft& aircraft, double alpha_rad, std::vector<RouteLeg> route, FlightPose start);

  /// Flies `dt_s` of simulation time in `air`; returns the steady state flown, in which
  /// ground speed and flight-path angle are along the aircraft's own track.
  GlideState step(double dt_s, const AirAt& air);

  const FlightPose& pose() const { return pose_; }
  bool finished() const { return leg_ >= route_.size(); }
  std::size_t leg() const { return leg_; }

 private:
  const Aircraft& aircraft_;
  double alpha_rad_;
  std::vector<RouteLeg> route_;
  FlightPose pose_;
  std::size_t leg_ = 0;
  double leg_done_ = 0.0;  ///< metres (straight) or radians turned (circle)
};

}  // namespace updraft::physics
