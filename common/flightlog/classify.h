#pragma once
/// Which class of aircraft flew a log: from what its header says (the glider type, HFGTY, in
/// free text; the competition class, HFCCL), or else from how it flew (the airspeed it circled
/// at, the speeds it glided at).

#include <optional>
#include <string>
#include <vector>

#include "detection/aircraft_class.h"
#include "flightlog/igc.h"

namespace updraft::flightlog {

struct ClassGuess {
  detection::AircraftClass aircraft_class = detection::AircraftClass::kSailplane;
  bool from_header = false;
  std::string reason;  ///< one sentence: what decided it
};

/// From the header: a competition class that names one ("Paraglider", "Standard", "15m",
/// "Hang gliding"...), or a glider type that names a maker or model of one class (Ozone,
/// Niviuk, Gin... for paragliders; Wills Wing, Moyes... for hang gliders; Schempp-Hirth,
/// Schleicher, DG, LS, Discus, Ventus, ASW... for sailplanes). nullopt when it says nothing
/// this knows ("NKN", "not set", empty, or an unknown name).
std::optional<ClassGuess> class_from_header(const Flight& flight);

/// What the flight's own speeds say (m/s): `circling_airspeeds_m_s` from the circles' wind
/// fits (the airspeed with the wind taken out), `straight_speeds_m_s` the airspeeds (or, with
/// no wind known, ground speeds) of straight flight. A paraglider circles below 12.5 m/s
/// (45 km/h) and glides below 16 m/s (58 km/h) nine times in ten; a sailplane circles above
/// 17 m/s (61 km/h); a hang glider in between.
ClassGuess class_from_speeds(const std::vector<double>& circling_airspeeds_m_s, const std::vector<double>& straight_speeds_m_s);

}  // namespace updraft::flightlog
