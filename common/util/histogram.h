#pragma once
/// Quantiles of many durations (latencies, lags) in constant memory: a log-linear
/// histogram, 32 buckets per power of two, so any quantile is reported to within 1/32
/// (3.2 %) above the true value, from 1 microsecond up to about 70 minutes. Not
/// thread-safe: one owner adds, or a lock around it.

#include <array>
#include <cstdint>

namespace updraft {

class DurationHistogram {
 public:
  /// A negative duration (clocks of two hosts apart) counts as zero.
  void add(double seconds);
  std::uint64_t count() const { return count_; }
  /// The smallest bucket bound that at least q of the durations are at or below, q in
  /// [0, 1]; 0 when empty.
  double quantile_s(double q) const;
  double max_s() const { return max_s_; }
  double mean_s() const { return count_ ? sum_s_ / static_cast<double>(count_) : 0.0; }

 private:
  static constexpr int kSubBuckets = 32;
  static constexpr int kOctaves = 32;  ///< 1 us * 2^32 = 71 min
  static int bucket_of(std::uint64_t us);
  static double upper_bound_s(int bucket);

  std::array<std::uint64_t, kSubBuckets * kOctaves + 1> buckets_{};  ///< the last: longer than 71 min
  std::uint64_t count_ = 0;
  double sum_s_ = 0.0;
  double max_s_ = 0.0;
};

}  // namespace updraft
