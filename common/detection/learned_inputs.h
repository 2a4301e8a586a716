#pragma once
/// What a learned detector sees of an aircraft at one instant: statistics of the recent
/// past over windows of time, not of samples, so that a log with a fix every second and one
/// with a fix every eight give inputs of the same meaning; and the same past as series on a
/// one-second grid, for a model that looks at the time series itself. Only what an IGC
/// logger or an autopilot has goes in: netto (from the vario and the polar), the turn rate,
/// the altitude, the airspeed. Causal: each input uses observations up to now.

#include <Eigen/Core>
#include <deque>

#include "detection/kinematics.h"

namespace updraft::detection {

/// The summary inputs, in order.
enum class SummaryInput : unsigned {
  kNettoNow,                                                       ///< the latest observation's netto (m/s)
  kNetto1s, kNetto2s, kNetto4s, kNetto8s, kNetto16s, kNetto32s,  ///< mean netto over the last 1 ... 32 s (m/s)
  kNettoTrend,                                          ///< last 8 s against the 8 s before (m/s)
  kNettoSpread16s,                                      ///< its standard deviation over 16 s (m/s)
  kTurn8s, kTurn30s,                                    ///< mean |turn rate| over 8 and 30 s (rad/s)
  kAltitudeClimb16s,                                    ///< height gained over 16 s, per second (m/s)
  kFixInterval,                                         ///< seconds since the previous observation
  kAirspeedChange8s,                                    ///< airspeed now less 8 s ago (m/s)
  kCount
};
constexpr std::size_t kSummaryInputs = static_cast<std::size_t>(SummaryInput::kCount);
/// "netto_2s_m_s", ...
const char* summary_input_name(std::size_t i);

/// The series channels, in order: netto (m/s) and |turn rate| (rad/s).
constexpr std::size_t kSeriesChannels = 2;

class InputHistory {
 public:
  /// The oldest past any input looks at; the series' span may not exceed it.
  static constexpr double kHistory_s = 40.0;

  /// One observation's motion (Kinematics), with the airspeed and height it was made at.
  void add(const Motion& m, double airspeed_m_s, double z_m);
  void clear() { samples_.clear(); }
  /// Seconds of past held (0 when empty).
  double span_s() const;

  /// The summary inputs now (kSummaryInputs values).
  void summary(Eigen::Ref<Eigen::VectorXd> out) const;
  /// The series now: for channel c and k = 0 ... n-1, the value at (now - (n - 1 - k) step_s)
  /// (the latest observation at or before that time; before the first, the first), stored at
  /// out[c * n + k]; n = round(span_s / step_s).
  void series(Eigen::Ref<Eigen::VectorXd> out, double span_s, double step_s) const;

 private:
  struct Sample {
    double t_s, dt_s, netto_m_s, turn_rad_s, airspeed_m_s, z_m;
  };
  /// Time-weighted mean of `member` over (now - window_s, now] (each sample stands for the
  /// interval that ends at it); the latest sample's value where the window is shorter than it.
  double mean(double Sample::*member, double window_s, double end_ago_s = 0.0) const;
  double value_at(double Sample::*member, double t_s) const;
  std::deque<Sample> samples_;
};

}  // namespace updraft::detection
