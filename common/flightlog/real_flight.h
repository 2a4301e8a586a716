#pragma once
/// A real flight as detectors see it, and how to score them without the air's truth: the
/// pilot's circling climbs are the thermals; a detector is good if it says "rising" before
/// a climb starts and seldom in straight glides through sinking air.

#include <string>
#include <vector>

#include "detection/detectors.h"
#include "flightlog/igc.h"
#include "util/units.h"

namespace updraft::flightlog {

/// A log's fixes as observations in a local frame (metres east and north of the first fix,
/// physics::LocalFrame) on a clock from the first fix: what flightlog::read_flight makes of it.
struct Track {
  std::vector<detection::Observation> observations;
  std::vector<std::int64_t> utc_us;  ///< per observation
  std::vector<std::string> notes;    ///< what was read, assumed, estimated and dropped
};

struct ClimbOptions {
  double window_s = 30.0;       ///< circling: the track turns >= min_turn within this window
  double min_turn_rad = M_PI;   ///< 180 deg
  double merge_gap_s = 20.0;    ///< circling episodes closer than this are one
  double min_duration_s = 40.0;  ///< a climb: circling this long
  double min_gain_m = 30.0;      ///< that gained this much
};

struct Climb {
  std::size_t first = 0, last = 0;  ///< observation indices
  double start_s = 0.0, end_s = 0.0;
  double gain_m = 0.0;
  double rate_m_s = 0.0;
};

/// Per observation: inside a circling episode (of any length or gain).
std::vector<bool> circling_mask(const Track& track, const ClimbOptions& options = {});
/// The circling climbs: circling episodes long enough that gained height.
std::vector<Climb> find_climbs(const Track& track, const ClimbOptions& options = {});

struct CallAt {
  double t_s = 0.0;
  learning::Verdict verdict = learning::Verdict::kUncertain;
};

struct RealFlightOptions {
  double lookback_s = 120.0;        ///< a "rising" episode may lead into a climb from this far
  double sinking_netto_m_s = -0.3;  ///< straight glide "through sinking air" below this netto
  double sinking_window_s = 60.0;   ///< netto is averaged over this (centred) to say so
};

/// A climb is called by the "rising" episode that is still on when it starts (its lead is
/// how long before), or else by the first "rising" within the climb (a negative lead).
struct ClimbCall {
  bool called = false;
  double lead_s = 0.0;  ///< climb start - start of the calling episode (positive = before)
};

struct RealFlightScore {
  std::vector<ClimbCall> climbs;
  std::size_t called = 0;
  double median_lead_s = 0.0;
  double sink_glide_hours = 0.0;
  std::size_t rising_in_sink = 0;  ///< "rising" episodes that start in straight sinking glide
  double rising_in_sink_per_hour = 0.0;
  double rising_fraction_in_climbs = 0.0;  ///< of calls made while climbing
};

/// `netto_m_s`: per observation, the reference netto (NaN where unknown), which decides
/// "sinking air"; `calls` in time order.
RealFlightScore score_real_flight(const Track& track, const std::vector<Climb>& climbs,
                                  const std::vector<bool>& circling, const std::vector<double>& netto_m_s,
                                  const std::vector<CallAt>& calls, const RealFlightOptions& options = {});

}  // namespace updraft::flightlog
