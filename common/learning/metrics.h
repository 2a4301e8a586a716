#pragma once
/// The paper's error measures: target class, relative error delta (eq. 5), statistics over
/// repeated runs, and the zone of uncertainty.

#include <vector>

namespace updraft::learning {

/// t = +1 for rising air (w > 0), -1 for sinking or still air (w <= 0).
inline double target_for(double w_m_s) { return w_m_s > 0.0 ? 1.0 : -1.0; }

/// delta = (X_k - X_t) / X_t * 100 %, X_k the network output, X_t the target.
inline double relative_error_pct(double output, double target) { return (output - target) / target * 100.0; }

/// The output's sign disagrees with the target (y = 0 counts as "not rising").
inline bool misclassified(double output, double target) { return target > 0.0 ? output <= 0.0 : output > 0.0; }

/// The detector's verdict on one output: certain only within `tolerance` of +-1 (the
/// paper's rule: values between are the zone of uncertainty).
enum class Verdict : unsigned char { kSinking = 0, kUncertain = 1, kRising = 2 };
inline Verdict classify(double output, double tolerance) {
  if (output >= 1.0 - tolerance) return Verdict::kRising;
  if (output <= -1.0 + tolerance) return Verdict::kSinking;
  return Verdict::kUncertain;
}

/// Percentile p in [0, 100] of `sorted` (ascending), linear between order statistics.
double percentile_sorted(const std::vector<double>& sorted, double p);

struct ZoneInterval {
  bool found = false;
  double lo_m_s = 0.0;
  double hi_m_s = 0.0;
  double width_m_s() const { return found ? hi_m_s - lo_m_s : 0.0; }
  double centre_m_s() const { return found ? 0.5 * (lo_m_s + hi_m_s) : 0.0; }
};

/// The smallest interval holding every grid point flagged in `flagged`, each grid point
/// standing for the cell of half a grid step either side of it (so one flagged point of a
/// 0.01 m/s grid is a zone 0.01 m/s wide). `w_grid` is evenly spaced and ascending.
ZoneInterval zone_hull(const std::vector<double>& w_grid, const std::vector<bool>& flagged);

}  // namespace updraft::learning
