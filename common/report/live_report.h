#pragma once
/// The report of a live flight (`updraft live`): every aircraft's detections, as the live
/// command received them over DDS, scored against the air's truth it received beside them.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "simulation/scoring.h"
#include "util/histogram.h"

namespace updraft::report {

/// One aircraft's live flight as received: the truth at each step, and each detection with
/// its detector's output.
struct LiveTrack {
  std::vector<simulation::TruthSample> truth;
  std::vector<simulation::DetectionSample> detections;
  std::vector<double> outputs;  ///< per detection
};

/// What the live flight was.
struct LiveRun {
  std::string experiment;
  std::string method;
  std::optional<std::string> model_id;
  std::optional<double> alpha_deg;
  double core_threshold_m_s = 0.0;
  unsigned gliders = 0;
};

/// Scores each track's detections against its truth (simulation::score_flight, the truth
/// sorted by time first) and writes into `dir`: score.json (the run, the latency from flight
/// state to detection, per aircraft its encounters, misses, false alarms and delays) and
/// flight_<id>.csv (one row per detection beside the truth at its time). Logs the scores:
/// per aircraft up to 16 of them, else the totals.
void write_live_report(const LiveRun& run, std::map<std::string, LiveTrack>& tracks, const DurationHistogram& latency,
                       const std::string& dir);

}  // namespace updraft::report
