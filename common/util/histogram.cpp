#include "util/histogram.h"

#include <algorithm>
#include <cmath>

namespace updraft {

int DurationHistogram::bucket_of(std::uint64_t us) {
  // Octave 0 holds 0 ... 31 us exactly; octave k >= 1 holds [32 << (k-1), 32 << k) in 32 steps.
  if (us < kSubBuckets) return static_cast<int>(us);
  const int top = 63 - __builtin_clzll(us);  // us in [2^top, 2^(top+1)), top >= 5
  const int octave = top - 4;
  const int sub = static_cast<int>((us >> (top - 5)) - kSubBuckets);  // 0 ... 31
  if (octave >= kOctaves) return kOctaves * kSubBuckets;  // the overflow bucket
  return octave * kSubBuckets + sub;
}

double DurationHistogram::upper_bound_s(int bucket) {
  const int octave = bucket / kSubBuckets;
  const int sub = bucket % kSubBuckets;
  if (octave == 0) return static_cast<double>(sub + 1) * 1e-6;
  const double step_us = std::ldexp(1.0, octave - 1);  // width of one sub-bucket
  return (static_cast<double>(kSubBuckets + sub) + 1.0) * step_us * 1e-6;
}

void DurationHistogram::add(double seconds) {
  const double s = std::isfinite(seconds) ? std::max(0.0, seconds) : 0.0;
  const auto us = static_cast<std::uint64_t>(std::min(s * 1e6, 1.8e19));
  ++buckets_[static_cast<std::size_t>(bucket_of(us))];
  ++count_;
  sum_s_ += s;
  max_s_ = std::max(max_s_, s);
}

double DurationHistogram::quantile_s(double q) const {
  if (count_ == 0) return 0.0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < buckets_.size(); ++b) {
    seen += buckets_[b];
    if (seen < std::max<std::uint64_t>(rank, 1)) continue;
    return b + 1 == buckets_.size() ? max_s_ : std::min(upper_bound_s(static_cast<int>(b)), max_s_);
  }
  return max_s_;
}

}  // namespace updraft
