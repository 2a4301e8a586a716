#pragma once
/// Sets of simulated flights with truth, as detectors read them: gliders of a source's types
/// through a scenario's air, each through a field of thermals of its own (placed by its own
/// seed), recorded by an IGC logger (read back as a real log is, flightlog/reading.h) or an
/// autopilot; the truth at every observation. What a learned detector trains on, what every
/// method's thresholds are chosen on (validation), and what a benchmark judges them on, each
/// from seeds of its own: the same set description with another role's seed gives other
/// fields, other gliders, other air. Deterministic; a flight regenerated anywhere is the same.

#include <cstdint>
#include <string>
#include <vector>

#include "detection/observation.h"
#include "detection/sink_polar.h"
#include "experiment/config.h"

namespace updraft::simulation {

struct RecordedFlight {
  std::vector<detection::Observation> observations;
  std::vector<double> w_true_m_s;  ///< the thermals' w at each observation (without the gust)
  /// The detector's polar: for a log, the reader's estimate from its glides (as `updraft
  /// flight` runs the detectors); for the UAV's autopilot, the glider's, off by the set's
  /// polar error.
  detection::SinkPolar polar;
  std::string glider_type;
  double interval_s = 0.0;
  bool tas = false;
  double hours() const;
};

/// Flight `i` of a source (config::LearnedSource: scenario, glider types and fix intervals in
/// turn, recorder, TAS share, rougher air, a pilot who feels the air or a blind one) flown
/// through `scenario`, from `seed`. A log (source.igc) is read as `updraft flight` reads one,
/// its polar estimated from its glides; the autopilot's polar is the glider's off by up to
/// `polar_error` (a share of the sink).
RecordedFlight record_flight(const experiment::ExperimentSpec& scenario, const config::LearnedSource& source, std::size_t i,
                             std::uint64_t seed, double polar_error);

/// Flights 0 ... count-1 of a source, flight i from derive_seed(seed, i), on `threads` threads
/// (0: the machine's cores; the flights do not depend on it).
std::vector<RecordedFlight> record_flights(const experiment::ExperimentSpec& scenario, const config::LearnedSource& source,
                                           std::size_t count, std::uint64_t seed, double polar_error, unsigned threads = 0);

}  // namespace updraft::simulation
