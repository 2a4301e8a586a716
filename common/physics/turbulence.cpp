#include "physics/turbulence.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace updraft::physics {

DrydenVertical::DrydenVertical(double sigma_m_s, double length_m, double airspeed_m_s, double dt_s, std::uint64_t seed)
    : sigma_m_s_(sigma_m_s), rng_(seed) {
  if (!(length_m > 0.0) || !(airspeed_m_s > 0.0) || !(dt_s > 0.0) || !(sigma_m_s >= 0.0))
    throw std::invalid_argument("Dryden gusts need sigma >= 0 and a positive scale length, airspeed and step");
  const double tau_s = length_m / airspeed_m_s;
  a_ = std::exp(-dt_s / tau_s);
  b_ = std::sqrt(3.0) * tau_s / dt_s;
  // Stationary covariance of the two lags driven by unit white noise u, in closed form:
  // x1' = a x1 + c u;  x2' = a x2 + c x1' = a x2 + c a x1 + c^2 u  (c = 1 - a), so
  // p11 (1 - a^2) = c^2;  p12 (1 - a^2) = c a^2 p11 + c^3;
  // p22 (1 - a^2) = (c a)^2 p11 + 2 c a^2 p12 + c^4.
  const double c = 1.0 - a_;
  const double d = 1.0 - a_ * a_;
  const double p11 = c * c / d;
  const double p12 = (c * a_ * a_ * p11 + c * c * c) / d;
  const double p22 = ((c * a_) * (c * a_) * p11 + 2.0 * c * a_ * a_ * p12 + c * c * c * c) / d;
  // y = x2 + k (x1 - x2) with k = b c: the numerator's lead, the difference of the lags.
  const double k = b_ * c;
  const double var_y = (1 - k) * (1 - k) * p22 + 2.0 * k * (1 - k) * p12 + k * k * p11;
  gain_ = var_y > 0.0 ? sigma_m_s_ / std::sqrt(var_y) : 0.0;
  // Start from the stationary distribution, not from rest (else the first L/V or two
  // would be calmer than sigma).
  if (sigma_m_s_ > 0.0) {
    const double l11 = std::sqrt(p11);
    const double l21 = p12 / l11;
    const double l22 = std::sqrt(std::max(0.0, p22 - l21 * l21));
    const double z1 = rng_.normal(), z2 = rng_.normal();
    x1_ = l11 * z1;
    x2_ = l21 * z1 + l22 * z2;
  }
}

double DrydenVertical::next() {
  if (sigma_m_s_ == 0.0) return 0.0;
  const double u = rng_.normal();
  const double c = 1.0 - a_;
  x1_ = a_ * x1_ + c * u;
  x2_ = a_ * x2_ + c * x1_;
  const double k = b_ * c;
  return gain_ * (x2_ + k * (x1_ - x2_));
}

}  // namespace updraft::physics
