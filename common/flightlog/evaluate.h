#pragma once
/// Every detector on the same real flight, scored against what the pilot did.

#include <map>

#include "flightlog/real_flight.h"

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
  Track track;
  std::vector<bool> circling;
  std::vector<Climb> climbs;
  std::vector<double> netto_m_s;  ///< per observation, a minute's centred mean (the sinking-air reference)
  std::vector<MethodRun> methods;
};

/// Runs each detector of `detectors` (its method and parameters) over the flight, in time
/// order, and scores them.
FlightEvaluation evaluate_flight(const Flight& flight, const detection::SinkPolar& polar,
                                 const std::vector<detection::DetectorOptions>& detectors,
                                 const ClimbOptions& climb_options = {}, const RealFlightOptions& options = {});

/// Runs each method in `methods` over the flight (one detector each, in time order) with
/// `base` for their parameters, and scores them.
FlightEvaluation evaluate_flight(const Flight& flight, const detection::SinkPolar& polar,
                                 const std::vector<detection::Method>& methods,
                                 const detection::DetectorOptions& base, const ClimbOptions& climb_options = {},
                                 const RealFlightOptions& options = {});

}  // namespace updraft::flightlog
