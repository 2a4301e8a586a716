#pragma once
/// Scoring live detections against the air's truth, outside the detector: how long after
/// entering a thermal's core the detector says "rising", how often it says so in air that
/// is not rising (false alarms per flight hour), and which thermals it missed.

#include <vector>

#include "learning/metrics.h"

namespace updraft::simulation {

/// Air truth at the aircraft, time-ordered.
struct TruthSample {
  double t_s = 0.0;
  double vertical_m_s = 0.0;
};

/// One published detection, time-ordered by the time its input was measured.
struct DetectionSample {
  double t_s = 0.0;
  learning::Verdict verdict = learning::Verdict::kUncertain;
};

struct ScoringOptions {
  /// The glider is in a thermal's core while the true w is at least this.
  double core_threshold_m_s = 1.0;
  /// A "rising" episode that starts where the true w is below this is a false alarm: the
  /// label's threshold (what a learned detector is taught to call rising), for every method.
  double false_alarm_below_m_s = 0.5;
};

struct Encounter {
  double enter_s = 0.0;
  double exit_s = 0.0;
  bool detected = false;
  double delay_s = 0.0;  ///< first "rising" at or after entry, within the encounter
};

struct FlightScore {
  std::vector<Encounter> encounters;
  std::size_t missed = 0;
  std::size_t false_alarms = 0;  ///< "rising" episodes that start where true w < false_alarm_below_m_s
  double flight_hours = 0.0;
  double false_alarms_per_hour = 0.0;
  double mean_delay_s = 0.0;  ///< over detected encounters
  double max_delay_s = 0.0;
};

FlightScore score_flight(const std::vector<TruthSample>& truth, const std::vector<DetectionSample>& detections,
                         const ScoringOptions& options = {});

}  // namespace updraft::simulation
