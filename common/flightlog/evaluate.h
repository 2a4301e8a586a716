#pragma once
/// Every detector on the same real flight, scored against what the pilot did.

#include <map>

#include <optional>

#include "flightlog/reading.h"

namespace updraft::flightlog {

struct MethodRun {
  std::string method;  ///< "netto", "ekf", ...
  std::string id;      ///< the detector's id (parameters, or the model)
  std::vector<CallAt> calls;
  std::vector<double> output;          ///< per call
  std::vector<std::string> missing;    ///< inputs it lacked
  RealFlightScore score;
};

struct FlightEvaluation {
  FlightReading reading;  ///< the log as read: its track, and what was assumed and estimated
  std::optional<detection::SinkPolar> polar;  ///< the one the detectors ran with
  std::string polar_source;                   ///< where it came from, one line
  std::vector<bool> circling;
  std::vector<Climb> climbs;
  std::vector<double> netto_m_s;  ///< per observation, a minute's centred mean (the sinking-air reference)
  std::vector<MethodRun> methods;
};

/// Runs each detector of `detectors` (its method and parameters) over the flight read as
/// `reading`, in time order, with `polar` (from `polar_source`, for the report), and scores them.
FlightEvaluation evaluate_flight(FlightReading reading, const detection::SinkPolar& polar, const std::string& polar_source,
                                 const std::vector<detection::DetectorOptions>& detectors,
                                 const ClimbOptions& climb_options = {}, const RealFlightOptions& options = {});

}  // namespace updraft::flightlog
