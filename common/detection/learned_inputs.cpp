#include "detection/learned_inputs.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace updraft::detection {

const char* summary_input_name(std::size_t i) {
  static const char* const names[] = {"netto_now_m_s", "netto_1s_m_s", "netto_2s_m_s",  "netto_4s_m_s",     "netto_8s_m_s",     "netto_16s_m_s",
                                      "netto_32s_m_s", "netto_trend_m_s",  "netto_spread_m_s", "turn_8s_rad_s",
                                      "turn_30s_rad_s", "altitude_climb_16s_m_s", "fix_interval_s", "airspeed_change_8s_m_s"};
  static_assert(sizeof names / sizeof names[0] == kSummaryInputs);
  return i < kSummaryInputs ? names[i] : "?";
}

void InputHistory::add(const Motion& m, double airspeed_m_s, double z_m) {
  if (!samples_.empty() && m.t_s <= samples_.back().t_s) samples_.clear();  // a new flight
  samples_.push_back({m.t_s, m.dt_s, m.netto_m_s, std::abs(m.turn_rate_rad_s), airspeed_m_s, z_m});
  while (samples_.size() > 1 && samples_.back().t_s - samples_[1].t_s >= kHistory_s) samples_.pop_front();
}

double InputHistory::span_s() const { return samples_.empty() ? 0.0 : samples_.back().t_s - samples_.front().t_s; }

double InputHistory::mean(double Sample::*member, double window_s, double end_ago_s) const {
  if (samples_.empty()) return 0.0;
  const double to = samples_.back().t_s - end_ago_s, from = to - window_s;
  double sum = 0.0, weight = 0.0;
  // Each sample stands for (t - dt, t]; the first one held for one interval before it.
  for (auto it = samples_.rbegin(); it != samples_.rend(); ++it) {
    const double t1 = it->t_s, dt = it->dt_s > 0 ? it->dt_s : 1.0, t0 = t1 - dt;
    if (t0 >= to) continue;
    if (t1 <= from) break;
    const double overlap = std::min(t1, to) - std::max(t0, from);
    if (overlap > 0) {
      sum += overlap * ((*it).*member);
      weight += overlap;
    }
  }
  if (weight > 0) return sum / weight;
  return value_at(member, to);
}

double InputHistory::value_at(double Sample::*member, double t_s) const {
  // The latest sample at or before t; the first one before them all.
  for (auto it = samples_.rbegin(); it != samples_.rend(); ++it)
    if (it->t_s <= t_s) return (*it).*member;
  return samples_.front().*member;
}

void InputHistory::summary(Eigen::Ref<Eigen::VectorXd> out) const {
  if (out.size() != static_cast<Eigen::Index>(kSummaryInputs)) throw std::invalid_argument("InputHistory::summary: wrong size");
  if (samples_.empty()) throw std::logic_error("InputHistory::summary: no observation yet");
  const auto& now = samples_.back();
  out(0) = now.netto_m_s;
  const double windows[] = {1, 2, 4, 8, 16, 32};
  for (int k = 0; k < 6; ++k) out(k + 1) = mean(&Sample::netto_m_s, windows[k]);
  out(7) = mean(&Sample::netto_m_s, 8) - mean(&Sample::netto_m_s, 8, 8);
  {
    const double m16 = mean(&Sample::netto_m_s, 16);
    double sum = 0.0, weight = 0.0;
    for (const auto& s : samples_) {
      if (s.t_s <= now.t_s - 16.0) continue;
      const double w = s.dt_s > 0 ? s.dt_s : 1.0;
      sum += w * (s.netto_m_s - m16) * (s.netto_m_s - m16);
      weight += w;
    }
    out(8) = weight > 0 ? std::sqrt(sum / weight) : 0.0;
  }
  out(9) = mean(&Sample::turn_rad_s, 8);
  out(10) = mean(&Sample::turn_rad_s, 30);
  const double z_then = value_at(&Sample::z_m, now.t_s - 16.0);
  const double t_then = std::max(samples_.front().t_s, now.t_s - 16.0);
  out(11) = now.t_s > t_then ? (now.z_m - z_then) / (now.t_s - t_then) : 0.0;
  out(12) = now.dt_s;
  out(13) = now.airspeed_m_s - value_at(&Sample::airspeed_m_s, now.t_s - 8.0);
}

void InputHistory::series(Eigen::Ref<Eigen::VectorXd> out, double span_s, double step_s) const {
  const auto n = static_cast<Eigen::Index>(std::lround(span_s / step_s));
  if (out.size() != static_cast<Eigen::Index>(kSeriesChannels) * n) throw std::invalid_argument("InputHistory::series: wrong size");
  if (samples_.empty()) throw std::logic_error("InputHistory::series: no observation yet");
  const double now = samples_.back().t_s;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = now - static_cast<double>(n - 1 - k) * step_s;
    out(k) = value_at(&Sample::netto_m_s, t);
    out(n + k) = value_at(&Sample::turn_rad_s, t);
  }
}

}  // namespace updraft::detection
