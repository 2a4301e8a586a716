#pragma once
/// From successive observations of one aircraft to what detectors reason with: track,
/// turn rate and the bank it implies, total-energy climb and netto (the air's own vertical
/// speed: the climb with the polar's sink at the measured airspeed and bank removed).

#include <optional>

#include "detection/observation.h"
#include "detection/sink_polar.h"

namespace updraft::detection {

struct Motion {
  double t_s = 0.0;
  double dt_s = 0.0;               ///< since the previous observation (0 for the first)
  double track_rad = 0.0;          ///< over ground, clockwise from north
  double turn_rate_rad_s = 0.0;    ///< positive = right
  double bank_rad = 0.0;           ///< of a coordinated turn at that rate: atan(V omega / g)
  double te_climb_m_s = 0.0;       ///< total-energy climb of the aircraft
  double polar_sink_m_s = 0.0;     ///< the polar's sink at this airspeed, bank and height
  double density_ratio = 1.0;      ///< rho / rho0 at this height (ISA)
  double netto_m_s = 0.0;          ///< te_climb + polar_sink: the air's vertical speed
  bool circling = false;           ///< |bank| above the circling threshold
};

struct KinematicsOptions {
  double max_bank_rad = 1.05;          ///< turn rates that imply more bank are clamped (60 deg)
  double circling_bank_rad = 0.17;     ///< 10 deg: straight below, circling above
  double max_gap_s = 30.0;             ///< a longer gap between observations restarts the track
};

/// One aircraft's track; feed observations in time order.
class Kinematics {
 public:
  explicit Kinematics(SinkPolar polar, KinematicsOptions options = {}) : polar_(polar), options_(options) {}

  /// nullopt for the first observation after a (re)start: a rate needs two. Throws
  /// InputError if the observation lacks airspeed, vertical speed or a finite position.
  std::optional<Motion> update(const Observation& o);
  void reset() { last_.reset(); }
  const SinkPolar& polar() const { return polar_; }

 private:
  SinkPolar polar_;
  KinematicsOptions options_;
  std::optional<Observation> last_;
  double last_track_rad_ = 0.0;
  bool first_track_ = true;  ///< no track to turn from yet
};

/// Wraps an angle difference into (-pi, pi].
double wrap_pi(double angle_rad);

}  // namespace updraft::detection
