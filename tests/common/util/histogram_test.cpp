#include "util/histogram.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace updraft {
namespace {

TEST(DurationHistogram, EmptyReportsZero) {
  DurationHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.quantile_s(0.99), 0.0);
  EXPECT_EQ(h.mean_s(), 0.0);
}

TEST(DurationHistogram, SmallDurationsAreExactToTheMicrosecond) {
  DurationHistogram h;
  for (int us = 1; us <= 20; ++us) h.add(us * 1e-6);
  EXPECT_NEAR(h.quantile_s(0.5), 10e-6 + 1e-6, 1e-12);  // the bucket [10, 11) us
  EXPECT_NEAR(h.max_s(), 20e-6, 1e-15);
  EXPECT_NEAR(h.mean_s(), 10.5e-6, 1e-15);
}

TEST(DurationHistogram, QuantilesAreWithinThreePercentAboveTheTruth) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> d(std::log(0.004), 1.0);  // latencies around 4 ms
  std::vector<double> all;
  DurationHistogram h;
  for (int i = 0; i < 100000; ++i) {
    const double s = d(rng);
    all.push_back(s);
    h.add(s);
  }
  std::sort(all.begin(), all.end());
  for (double q : {0.5, 0.9, 0.99, 0.999}) {
    const double truth = all[static_cast<std::size_t>(q * all.size()) - 1];
    EXPECT_GE(h.quantile_s(q), truth * (1 - 1e-9)) << q;
    EXPECT_LE(h.quantile_s(q), truth * 1.032 + 1e-6) << q;
  }
  EXPECT_EQ(h.quantile_s(1.0), all.back());
  EXPECT_EQ(h.count(), 100000u);
}

TEST(DurationHistogram, NegativeAndNonFiniteDurationsCountAsZero) {
  DurationHistogram h;
  h.add(-0.5);
  h.add(std::numeric_limits<double>::quiet_NaN());
  h.add(0.25);
  EXPECT_EQ(h.count(), 3u);
  EXPECT_LE(h.quantile_s(0.5), 1e-6);
  EXPECT_EQ(h.max_s(), 0.25);
}

TEST(DurationHistogram, HugeDurationsLandInTheLastBucket) {
  DurationHistogram h;
  h.add(1e9);
  EXPECT_EQ(h.quantile_s(0.5), 1e9);
}

}  // namespace
}  // namespace updraft
