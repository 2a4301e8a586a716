#pragma once
/// The report of detectors on one flight log (`updraft flight FILE.igc`): against the pilot's
/// circling climbs, and, for a simulated log with its truth file, against the truth too; and
/// the summary of a folder of logs (`updraft flight DIR`), per method, fix interval and
/// whether the log has TAS.

#include <optional>
#include <string>
#include <vector>

#include "simulation/flight_truth.h"
#include "flightlog/evaluate.h"

namespace updraft::report {

/// A log's evaluation and, where it has one, its truth's scores per method (in the
/// evaluation's method order) and the climbs matched against the glider's own.
struct FlightResult {
  flightlog::Flight flight;
  flightlog::FlightEvaluation evaluation;
  std::optional<simulation::FlightTruth> truth;
  std::vector<simulation::FlightScore> truth_scores;
  simulation::ClimbMatch climbs;
};

/// Scores the evaluation's methods against `truth` (and the climbs found against its own).
void score_with_truth(FlightResult& r, simulation::FlightTruth truth, const simulation::ScoringOptions& options = {});

/// Writes track.csv, score.json and report.md into `dir`.
void write_flight_report(const FlightResult& r, const std::string& dir);

/// Writes flights.md and flights.json into `dir`: per method, fix interval and TAS, the
/// logs' scores pooled (climbs called, lead, "rising" starts in sinking glide per hour; with
/// truth, encounters missed, mean delay and false alarms per hour).
void write_flights_summary(const std::vector<FlightResult>& results, const std::string& dir);

}  // namespace updraft::report
