#pragma once
/// Percentile bootstrap intervals over independent units (gliders): the statistic is
/// recomputed on resamples of the units drawn with replacement; its 2.5th and 97.5th
/// percentiles bound the 95 % interval. Seeded: the same inputs give the same interval.

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

namespace updraft::simulation {

struct Interval {
  double value = std::numeric_limits<double>::quiet_NaN();  ///< the statistic on every unit (NaN: none)
  double lo = std::numeric_limits<double>::quiet_NaN(), hi = std::numeric_limits<double>::quiet_NaN();
};

/// `statistic(picks)` computes the statistic over the units whose indices are in `picks`
/// (a unit may appear more than once). NaN statistics of a resample are left out.
Interval bootstrap(std::size_t units, const std::function<double(const std::vector<std::size_t>&)>& statistic,
                   std::uint64_t seed, unsigned resamples = 2000, double level = 0.95);

/// The ratio of two sums over the units, e.g. false alarms per hour = sum(alarms) / sum(hours),
/// with its interval; NaN where the denominator is 0.
Interval ratio_interval(const std::vector<double>& numerator, const std::vector<double>& denominator, std::uint64_t seed);

/// Paired: the difference of two such ratios over the same units, sum(a) / sum(a_den) less
/// sum(b) / sum(b_den), each resample the same units for both (two methods on the same
/// flights); NaN where a denominator is 0.
Interval paired_ratio_difference(const std::vector<double>& a, const std::vector<double>& a_den, const std::vector<double>& b,
                                 const std::vector<double>& b_den, std::uint64_t seed, unsigned resamples = 2000);

}  // namespace updraft::simulation
