#pragma once
/// The classes of aircraft that soar, each with a speed polar typical of it: what a flight
/// log is read with when it names no polar of its own, the prior an estimate from the log's
/// glides starts from, and the glider types the simulated logs fly.

#include <string>
#include <vector>

#include "detection/sink_polar.h"

namespace updraft::detection {

enum class AircraftClass { kSailplane, kParaglider, kHangGlider };

/// "sailplane", "paraglider", "hang-glider".
const char* aircraft_class_name(AircraftClass c);

/// What is typical of a class: its polar (three points, km/h and m/s, as pilots and glide
/// computers give them), the speeds its pilots fly, and the airspeeds it can fly at all.
struct ClassProfile {
  AircraftClass aircraft_class = AircraftClass::kSailplane;
  std::array<PolarPoint, 3> polar_points;  ///< m/s
  double cruise_m_s = 0.0;                 ///< straight flight between thermals
  double circling_m_s = 0.0;               ///< in a thermal
  double circling_bank_rad = 0.0;
  double min_airspeed_m_s = 0.0;           ///< below: not this class flying (stall, or a bad fix)
  double max_airspeed_m_s = 0.0;           ///< above: the same
  SinkPolar polar() const;
  /// "32:1.00,39:1.15,52:2.00" (km/h:m/s), as --polar takes it.
  std::string polar_text() const;
};

/// Sailplane: a standard-class Discus 2b at 312 kg (XCSoar's polar store: 0.66 m/s at 105 km/h,
/// 1.05 at 150, 2.00 at 200). Paraglider: a typical EN-B wing (about 1.0 m/s of sink at
/// 32 km/h, 1.15 at trim speed, 39 km/h, 2.0 at full speed bar, 52 km/h). Hang glider: an
/// intermediate flex wing (about 0.9 m/s at 38 km/h, 1.05 at 50 km/h, 2.3 at 80 km/h).
const ClassProfile& class_profile(AircraftClass c);

/// A glider type the simulated logs fly: its still-air sink polar and the speeds and bank its
/// pilot flies.
struct GliderType {
  std::string name;  ///< "discus-2b", ...: letters, digits, '-'
  SinkPolar polar;
  double cruise_m_s = 0.0;
  double circling_m_s = 0.0;
  double circling_bank_rad = 0.0;
};

/// Sailplanes from XCSoar's polar store (three points each, at the listed dry mass): a
/// standard-class Discus 2b, the ASK 21 trainer, the club-class Ka 8 and the 18 m LS-8;
/// flown at the speeds their pilots use (cruise near the speed of best glide in still air,
/// circling a little above minimum sink at 40 deg of bank).
std::vector<GliderType> sailplanes();
/// A paraglider and a hang glider ("paraglider", "hang-glider"): their class's typical polar
/// and speeds (class_profile).
std::vector<GliderType> free_flyers();
/// An experiment's own aircraft (the paper's airframe) as a glider type, "uav": its polar
/// fitted to the aircraft's steady glides, cruising at 1.3 and circling at 1.1 times its
/// minimum-sink speed, at 40 deg of bank.
GliderType aircraft_type(const physics::Aircraft& aircraft);
/// By name among sailplanes(), free_flyers() and "uav" (aircraft_type of `aircraft`);
/// InputError naming the choices.
GliderType glider_type(const std::string& name, const physics::Aircraft& aircraft);

}  // namespace updraft::detection
