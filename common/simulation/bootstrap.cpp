#include "simulation/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "learning/metrics.h"
#include "util/rng.h"

namespace updraft::simulation {

Interval bootstrap(std::size_t units, const std::function<double(const std::vector<std::size_t>&)>& statistic,
                   std::uint64_t seed, unsigned resamples, double level) {
  if (!(level > 0.0 && level < 1.0)) throw std::invalid_argument("bootstrap: level must lie in (0, 1)");
  Interval out;
  std::vector<std::size_t> all(units);
  for (std::size_t i = 0; i < units; ++i) all[i] = i;
  out.value = statistic(all);
  if (units == 0) {
    out.lo = out.hi = out.value;
    return out;
  }
  Rng rng(seed);
  std::vector<double> values;
  values.reserve(resamples);
  std::vector<std::size_t> picks(units);
  for (unsigned b = 0; b < resamples; ++b) {
    for (auto& p : picks) p = rng.below(units);
    const double v = statistic(picks);
    if (std::isfinite(v)) values.push_back(v);
  }
  if (values.empty()) {
    out.lo = out.hi = out.value;
    return out;
  }
  std::sort(values.begin(), values.end());
  out.lo = learning::percentile_sorted(values, 100.0 * (1.0 - level) / 2.0);
  out.hi = learning::percentile_sorted(values, 100.0 * (1.0 + level) / 2.0);
  return out;
}

Interval ratio_interval(const std::vector<double>& num, const std::vector<double>& den, std::uint64_t seed) {
  if (num.size() != den.size()) throw std::invalid_argument("ratio_interval: one numerator per denominator");
  return bootstrap(num.size(),
                   [&](const std::vector<std::size_t>& picks) {
                     double a = 0.0, b = 0.0;
                     for (auto i : picks) {
                       a += num[i];
                       b += den[i];
                     }
                     return b != 0.0 ? a / b : std::numeric_limits<double>::quiet_NaN();
                   },
                   seed);
}

Interval paired_ratio_difference(const std::vector<double>& a, const std::vector<double>& a_den, const std::vector<double>& b,
                                 const std::vector<double>& b_den, std::uint64_t seed, unsigned resamples) {
  if (a.size() != a_den.size() || b.size() != a.size() || b_den.size() != a.size())
    throw std::invalid_argument("paired_ratio_difference: one value of each per unit");
  return bootstrap(a.size(),
                   [&](const std::vector<std::size_t>& picks) {
                     double sa = 0.0, sad = 0.0, sb = 0.0, sbd = 0.0;
                     for (auto i : picks) {
                       sa += a[i];
                       sad += a_den[i];
                       sb += b[i];
                       sbd += b_den[i];
                     }
                     return sad != 0.0 && sbd != 0.0 ? sa / sad - sb / sbd : std::numeric_limits<double>::quiet_NaN();
                   },
                   seed, resamples);
}

}  // namespace updraft::simulation
