#pragma once
/// A simulated log's truth file (experiment/simulated_log.h), read back, and what scores a
/// detector on the log against it: the same encounters, delays, misses and false alarms as
/// `updraft compare` gives on its flights, and whether the climbs found in the log are the
/// ones the glider circled in.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "simulation/scoring.h"
#include "flightlog/real_flight.h"

namespace updraft::simulation {

struct FlightTruth {
  std::string path;
  double interval_s = 0.0;
  bool tas = false;
  std::string glider_type;
  std::vector<double> t_s;     ///< per fix, from the first fix
  std::vector<double> w_m_s;   ///< the thermals' w there (no gust)
  std::vector<double> z_m;
  std::vector<bool> circling;  ///< whether the glider circled
  /// The wind and the glider's polar (sink = a V^2 + b V + c) and cruise speed, where the
  /// file has them (simulated logs since the reader estimates both).
  std::optional<std::array<double, 2>> wind_m_s;
  std::optional<std::array<double, 3>> polar;
  double cruise_m_s = 0.0;
};

/// Throws InputError naming the file and the field for a file that is not one.
FlightTruth read_truth(const std::string& path);

/// The detector's calls on the log scored against the truth.
FlightScore score_against_truth(const FlightTruth& truth, const std::vector<flightlog::CallAt>& calls,
                                const ScoringOptions& options = {});

/// The glider's own circling climbs (circling episodes of at least `options.min_duration_s`
/// that gained at least `options.min_gain_m`), and which of them the climbs found in the log
/// overlap; climbs found that overlap none are spurious.
struct ClimbMatch {
  std::size_t circled = 0;   ///< the truth's climbs
  std::size_t found = 0;     ///< of them, overlapped by a climb found in the log
  std::size_t spurious = 0;  ///< climbs found in the log where the glider did not circle
};
ClimbMatch match_climbs(const FlightTruth& truth, const std::vector<flightlog::Climb>& found,
                        const flightlog::ClimbOptions& options = {});

}  // namespace updraft::simulation
