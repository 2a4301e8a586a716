#pragma once
/// A log read as its recorder wrote it, not as the spec says: the fixes that are fixes (no
/// time running backwards, no position or altitude jumping where no aircraft goes), the height
/// from the barometer or, where it is absent, zero or frozen, from the GNSS; each extension in
/// the unit the fixes show it has; the wind from the drift of the circles; the class of
/// aircraft from the header or the flight's own speeds; the sink polar from its straight
/// glides. The result says what it read, what it assumed and what it estimated.

#include <optional>
#include <string>
#include <vector>

#include "flightlog/classify.h"
#include "flightlog/igc.h"
#include "flightlog/polar_fit.h"
#include "flightlog/real_flight.h"
#include "flightlog/units.h"
#include "flightlog/wind.h"

namespace updraft::flightlog {

enum class AltitudeSource { kPressure, kGnss };
/// "pressure", "GNSS".
const char* altitude_source_name(AltitudeSource s);

struct ReadOptions {
  double max_ground_speed_m_s = 120.0;  ///< a fix this fast to and from both neighbours is a bad fix
  double max_climb_m_s = 40.0;          ///< the same for its height
  double gap_s = 30.0;                  ///< a longer step is a gap: no rate is taken across it
  double rate_span_s = 2.0;             ///< speeds and climbs from positions over at least this (causal)
  double airspeed_window_s = 8.0;       ///< without TAS: the airspeed from the steps over this (causal)
  double calibration_window_s = 10.0;   ///< a vario is compared with the altitude's slope over this, centred
                                        ///< (or over three fix intervals, if longer)
  double straight_margin_s = 30.0;      ///< glides for the polar: this far from any circling
  double glide_window_s = 20.0;         ///< one glide sample's span
  ClimbOptions circling;                ///< what counts as circling, for the wind
  CirclingWindOptions wind;
  PolarFitOptions polar;
};

struct FlightReading {
  Track track;  ///< its notes: every line of assumed, estimated and dropped below
  AltitudeSource altitude = AltitudeSource::kPressure;
  std::vector<ExtensionUnit> extensions;  ///< those this reader uses, each calibrated or dropped
  WindSeries wind{{}};
  ClassGuess aircraft;
  PolarFit polar{false, detection::class_profile(detection::AircraftClass::kSailplane).polar(), 0, 0.0, 0.0, 0.0, 0.0, ""};
  std::vector<std::string> read;       ///< what the log says and was taken as it is
  std::vector<std::string> assumed;    ///< what stands in for what the log lacks
  std::vector<std::string> estimated;  ///< what was found from the flight itself
  std::vector<std::string> dropped;    ///< fixes and extensions left out, with where
};

/// Throws InputError naming the file for a log with no usable fix or no height at all.
FlightReading read_flight(const Flight& flight, const ReadOptions& options = {});

}  // namespace updraft::flightlog
