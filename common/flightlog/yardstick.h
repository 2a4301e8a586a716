#pragma once
/// A real flight's detector judged with no polar and none of this reader's inferences: the
/// thermals are the circling climbs found from the B records alone (the heading from
/// successive fixes turning 300 deg or more within 40 s, held 40 s, gaining 50 m; the GNSS
/// altitude where the pressure altitude is 0 in most fixes), and a false start is a "rising"
/// episode that begins in sinking straight flight (30 s or more from any circling, the
/// altitude over the centred 60 s falling 0.3 m/s or more faster than the flight's median
/// straight flight). The same rules as the workspace's independent tools
/// (../shared/tools/thermals.py, score_track.py), so that the benchmark's real-flight figures
/// are theirs.

#include <set>
#include <utility>
#include <vector>

#include "flightlog/igc.h"
#include "flightlog/real_flight.h"

namespace updraft::flightlog {

struct YardstickScore {
  std::size_t thermals = 0;
  std::size_t called = 0;  ///< thermals with a "rising" call from 60 s before to 30 s after their start
  std::size_t false_starts = 0;
  double sinking_hours = 0.0;  ///< of sinking straight flight
  double rising_share = 0.0;   ///< of all calls
  double rising_sinking_hours = 0.0;  ///< "rising" calls in sinking straight flight, each for one fix interval
  /// Over the thermals called: how long after the circling began the window's first "rising"
  /// call came (0 where it came before): the pilot's own decision to circle is the reference
  /// for when the thermal was known, real logs having no truth to time a core by.
  double late_sum_s = 0.0;
};

/// What a flight's calls are scored against, found once: its thermals and its seconds of
/// sinking straight flight.
struct YardstickTrack {
  bool scored = false;  ///< fewer than 10 fixes: only the rising share is scored
  std::vector<std::pair<double, double>> thermals;  ///< start and end of each circling climb (s)
  std::set<long> sinking;                            ///< the whole seconds of sinking straight flight
  double sinking_hours = 0.0;
  double step_s = 1.0;  ///< the median fix interval
};
YardstickTrack yardstick_track(const Flight& flight);

/// `calls` (in time order) on the clock of the log's first fix (as flightlog::read_flight's
/// observations).
YardstickScore yardstick_score(const YardstickTrack& track, const std::vector<CallAt>& calls);
YardstickScore yardstick_score(const Flight& flight, const std::vector<CallAt>& calls);

}  // namespace updraft::flightlog
