#pragma once
/// What a pilot following a detector's calls loses, judged against the truth of simulated
/// flights, and the same search of every method's decision settings on the same flights
/// (validation flights, never the ones it is then judged on): the threshold at which
/// "rising" starts and the hysteresis below it at which it ends (for the EKF, its trigger and
/// its exit's McCready setting), and how long a "rising" must hold before it is called:
/// 16 x 4 x 4 settings each, by the same cost.

#include <string>
#include <vector>

#include "detection/detectors.h"
#include "flightlog/reading.h"
#include "flightlog/yardstick.h"
#include "simulation/flight_set.h"
#include "simulation/scoring.h"

namespace updraft::experiment {

/// The seconds of soaring a pilot loses per hour following the calls: each false alarm, each
/// second of delay into a core, each core missed, each second of "rising" in air whose true
/// w <= 0 (the learned block's costs, idl/experiment.proto).
struct CallCosts {
  double false_alarm_s = 30.0;
  double delay = 10.0;
  double miss_s = 300.0;
  double sink = 1.0;
  simulation::ScoringOptions scoring;  ///< cores, and what a false alarm is
};

struct Judged {
  double false_alarms_per_hour = 0, mean_delay_s = 0, missed_fraction = 0, rising_in_sink = 0, cost = 0;
  std::size_t encounters = 0, missed = 0, false_alarms = 0, detected = 0;
  double hours = 0, delay_sum_s = 0, sink_s = 0, rising_in_sink_s = 0;
};

/// One flight's calls: at each time, the true w there and whether the call was "rising".
struct FlightCalls {
  std::vector<double> t_s, w_true_m_s;
  std::vector<bool> rising;
};
Judged judge_calls(const std::vector<FlightCalls>& flights, const CallCosts& costs);
/// One flight's judgement (to pair flights between methods).
Judged judge_flight(const FlightCalls& flight, const CallCosts& costs);

/// A score per observation (a network's output, a netto) and the calls that thresholds with
/// hysteresis make of it: "rising" once above `on`, until at or below `off` (netto's rule) or
/// until below it (a learned detector's: detection::LearnedDetector).
struct FlightScores {
  std::vector<double> t_s, w_true_m_s, score;
};
enum class OffRule { kAtOrBelow, kBelow };
std::vector<FlightCalls> hysteresis_calls(const std::vector<FlightScores>& flights, double on, double off, OffRule rule);

/// The search every method gets: 16 thresholds 0.1 apart at which "rising" starts, 4
/// hysteresis steps below it at which it ends, and 4 confirmation times.
inline constexpr int kThresholdSteps = 16;
inline constexpr double kHysteresis[] = {0.0, 0.2, 0.4, 0.6};
inline constexpr double kNettoFirstOn_m_s = 0.0;  ///< netto: 0 ... 1.5 m/s
inline constexpr double kOutputFirstOn = -0.6;    ///< a network's output: -0.6 ... 0.9
inline constexpr double kOutputFloor = -0.95;     ///< ... ending no lower than this
/// The EKF's: its trigger 0 ... 1.5 m/s of netto, and its exit's McCready setting.
inline constexpr double kEkfMcCready_m_s[] = {-0.6, -0.3, 0.0, 0.3};
/// And for every method and setting, how long its "rising" must hold before it is called
/// (detection::Confirmation): most false starts on the real validation logs were episodes
/// of 5 s or less.
inline constexpr double kConfirm_s[] = {0.0, 2.0, 5.0, 10.0};
/// The settings each method's search tries.
inline constexpr std::size_t kSettingsSearched = kThresholdSteps * std::size(kHysteresis) * std::size(kConfirm_s);
/// `calls` as they are once each "rising" has held `confirm_s` (the detectors' own rule; the
/// simulated flights have no gap after their first call, so none is looked for).
FlightCalls confirmed(const FlightCalls& calls, double confirm_s);
/// A score's search: the first `on` at `first_on`, `off` no lower than `floor`, ended by
/// `off_rule`; `confirm` false: no confirmation tried (a learned model's own thresholds, which
/// its checkpoint carries without one).
struct ScoreSearch {
  double first_on = 0.0, floor = -1e9;
  OffRule off_rule = OffRule::kAtOrBelow;
  bool confirm = true;
};
inline constexpr ScoreSearch kNettoSearch{kNettoFirstOn_m_s, -1e9, OffRule::kAtOrBelow, true};  ///< 0 ... 1.5 m/s of netto
inline constexpr ScoreSearch kOutputSearch{kOutputFirstOn, kOutputFloor, OffRule::kBelow, true};  ///< -0.6 ... 0.9 of an output

/// What a search picks. Without `at`: the least cost. With `at` (another method's judgement
/// on the same flights, its operating point): the fewest false alarms among the settings
/// that miss no more cores, are on average no later into one, and say "rising" in sinking air
/// no longer (the least cost among equals); when none is, the least cost, and `matched` says
/// so. This is how one method is compared with another "at the same or less delay".
struct Thresholds {
  double on = 0.0, off = 0.0, confirm_s = 0.0;
  Judged judged;
  bool matched = false;  ///< `at` was given and the pick meets it
};
Thresholds best_thresholds(const std::vector<FlightScores>& flights, const ScoreSearch& search, const CallCosts& costs,
                           const Judged* at = nullptr);

/// Runs a detector over each flight (one detector per flight, its observations in order):
/// its calls, and its scores (the low-passed netto for the netto methods, the output for a
/// learned or neural one).
struct DetectorRun {
  FlightCalls calls;
  FlightScores scores;
};
std::vector<DetectorRun> run_detector(const detection::DetectorOptions& options, const std::vector<simulation::RecordedFlight>& flights);

/// A method tuned: its settings (options), how they read, and what they cost on the flights.
struct Tuning {
  detection::DetectorOptions options;
  std::string setting;  ///< "rising above 0.6 m/s until below 0.2 m/s", ...
  Judged judged;
  std::size_t settings_tried = 0;
  bool matched = false;  ///< as Thresholds::matched
};
/// The setting of `base`'s method on `flights` that the search picks (the least cost, or, with
/// `at`, as best_thresholds says); the learned method's model's rising_on and rising_off are
/// set in `options.model`.
Tuning tune_method(const detection::DetectorOptions& base, const std::vector<simulation::RecordedFlight>& flights, const CallCosts& costs,
                   const Judged* at = nullptr);

/// A real log read as `updraft flight` reads it (no polar given), with what the yardstick
/// scores its calls against.
struct RealLog {
  std::string name;  ///< the file's name
  flightlog::FlightReading reading;
  flightlog::YardstickTrack track;
  double hours = 0.0;  ///< from its first observation to its last
};
/// Reads each log; throws InputError naming a file that cannot be read.
std::vector<RealLog> read_real_logs(const std::vector<std::string>& paths);

/// A method's calls on real logs, scored by the yardstick and pooled.
struct RealJudged {
  flightlog::YardstickScore score;  ///< summed over the logs; rising_share the mean over them
  std::size_t flights_over_80 = 0;  ///< logs where "rising" is more than 80 % of the calls
  double hours = 0.0;
  /// What a pilot following the calls loses per hour by the yardstick, the costs of the
  /// simulated flights': each false start (false_alarm_s), each thermal not called (miss_s),
  /// each second of "rising" in sinking straight flight (sink), each second a thermal was
  /// called after its circling began (delay).
  double cost = 0.0;
};
RealJudged judge_on_real(const detection::DetectorOptions& options, const std::vector<RealLog>& logs, const CallCosts& costs);

/// The least-cost setting of `base`'s method on real logs by that cost: the same grid as
/// tune_method's (16 thresholds x 4 hysteresis steps, the EKF's trigger x McCready setting;
/// x 4 confirmation times), only judged by the yardstick instead of the truth, which real
/// logs do not have: the delay into a core is the time a call came after the pilot began to
/// circle (YardstickScore::late_sum_s), at the simulated flights' cost per second.
struct RealTuning {
  detection::DetectorOptions options;
  std::string setting;
  RealJudged judged;
  std::size_t settings_tried = 0;
  std::vector<double> costs;  ///< of each setting tried, in the search's order (thresholds, hysteresis, confirmation)
  bool matched = false;       ///< as Thresholds::matched
};
/// With `at` (another method's judgement on the same logs): the fewest false starts among the
/// settings that call at least as many thermals, on average no later after the circling
/// began, and say "rising" in sinking straight flight no longer (the least cost among
/// equals); none such: the least cost, `matched` false.
RealTuning tune_on_real(const detection::DetectorOptions& base, const std::vector<RealLog>& logs, const CallCosts& costs,
                        const RealJudged* at = nullptr);

/// The real-log targets' own rule (issue 34's): call at least `called_share` of the
/// yardstick's thermals, with at most `flights_over_80` logs where "rising" is more than 80 %
/// of the calls; among the settings that do, the fewest false starts. Logs with no thermal
/// meet it with no setting.
struct RealTarget {
  double called_share = 0.9;
  std::size_t flights_over_80 = 0;
};
bool meets_target(const RealJudged& j, const RealTarget& target);
/// The same grid as tune_on_real's, picked by that rule (the least cost among equals; none
/// meets it: the least cost, `matched` false).
RealTuning tune_on_real_to_target(const detection::DetectorOptions& base, const std::vector<RealLog>& logs, const CallCosts& costs,
                                  const RealTarget& target = {});

}  // namespace updraft::experiment
