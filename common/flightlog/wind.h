#pragma once
/// The wind from the drift of circles, where a log has no airspeed (as XCSoar's circling wind
/// does it from the ground speed over a full turn). In a steady turn the aircraft's velocity
/// through the air keeps its length and turns at an even rate, so the ground velocities of one
/// circle lie on a circle whose centre is the wind and whose radius is the airspeed. The
/// velocities are the chords between successive fixes (a chord turns as evenly as the
/// velocity, so its circle has the same centre at any fix interval); a least-squares circle
/// through them (Kasa's fit) gives both, and a fit that the velocities do not follow, or that
/// leaves part of the turn uncovered, is not taken.

#include <vector>

namespace updraft::flightlog {

/// One circle's estimate.
struct CircleWind {
  double start_s = 0.0, end_s = 0.0;
  double east_m_s = 0.0, north_m_s = 0.0;  ///< the wind (where the air goes)
  double airspeed_m_s = 0.0;               ///< the circle's radius in velocity
  double residual_m_s = 0.0;               ///< RMS distance of the velocities from that circle
  std::size_t points = 0;
};

struct CirclingWindOptions {
  std::size_t min_points = 6;        ///< chords per fit (several turns at long fix intervals)
  double max_gap_s = 12.0;           ///< a longer step between fixes ends the circle
  double min_airspeed_m_s = 4.0;
  double max_airspeed_m_s = 80.0;
  double max_wind_fraction = 0.8;    ///< of the airspeed: a faster wind closes no circle over ground
  double max_residual_fraction = 0.25;  ///< of the airspeed
  double min_coverage_rad = 4.19;    ///< of the turn the chords' directions must cover (240 deg)
  double min_turn_rate_rad_s = 0.105;  ///< chords turning slower over turn_check_s (a full turn a minute) are not circling
  double turn_check_s = 4.0;
};

/// The circles flown in the circling episodes of a path (`circling`: per fix), one estimate
/// each that passes the checks, in time order.
std::vector<CircleWind> circling_wind(const std::vector<double>& t_s, const std::vector<double>& x_m,
                                      const std::vector<double>& y_m, const std::vector<bool>& circling,
                                      const CirclingWindOptions& options = {});

/// The wind at a time from the circles before it: the component-wise median of the last (up
/// to) five estimates that ended within the hour before; before the first circle, the first
/// five's; more than an hour after the last, the last's.
/// `known` is false only when there is no estimate at all.
class WindSeries {
 public:
  explicit WindSeries(std::vector<CircleWind> circles) : circles_(std::move(circles)) {}
  struct At {
    bool known = false;
    bool from_later = false;  ///< before the first circle: taken from it
    double east_m_s = 0.0, north_m_s = 0.0;
  };
  At at(double t_s) const;
  const std::vector<CircleWind>& circles() const { return circles_; }
  /// The median of every circle's: the flight's wind in one figure (0 without circles).
  At overall() const;

 private:
  std::vector<CircleWind> circles_;
};

}  // namespace updraft::flightlog
