#include "simulation/bootstrap.h"

#include <gtest/gtest.h>

#include <cmath>

#include "util/rng.h"

using namespace updraft;
using namespace updraft::simulation;

TEST(Bootstrap, TheIntervalOfAMeanCoversTheTrueMeanAboutAsOftenAsItSays) {
  // GIVEN 200 samples of 40 units each from a population of mean 3, sd 2
  Rng rng(42);
  int covered = 0;
  double width_sum = 0.0;
  const int trials = 200;
  for (int trial = 0; trial < trials; ++trial) {
    std::vector<double> x(40), ones(40, 1.0);
    for (auto& v : x) v = 3.0 + 2.0 * rng.normal();
    // WHEN the mean's 95 % interval is bootstrapped
    const auto i = ratio_interval(x, ones, 1000 + static_cast<std::uint64_t>(trial));
    EXPECT_LE(i.lo, i.value);
    EXPECT_GE(i.hi, i.value);
    if (i.lo <= 3.0 && 3.0 <= i.hi) ++covered;
    width_sum += i.hi - i.lo;
  }
  // THEN it holds the true mean in about 95 % of the samples (the percentile bootstrap runs a
  // little short at n = 40), and is about as wide as 2 x 1.96 sd / sqrt(n)
  EXPECT_GE(covered, 170);
  EXPECT_LE(covered, 199);
  EXPECT_NEAR(width_sum / trials, 2 * 1.96 * 2.0 / std::sqrt(40.0), 0.15);
}

TEST(Bootstrap, ARatioOfSumsWeighsUnitsByTheirDenominators) {
  // One long flight with 2 alarms in 2 h, three short ones without: 2 alarms in 2.3 h.
  const std::vector<double> alarms{2, 0, 0, 0}, hours{2.0, 0.1, 0.1, 0.1};
  const auto i = ratio_interval(alarms, hours, 7);
  EXPECT_DOUBLE_EQ(i.value, 2.0 / 2.3);
  EXPECT_GE(i.lo, 0.0);
  EXPECT_GT(i.hi, i.value);
  // Seeded: the same interval again; another seed, another resampling.
  const auto again = ratio_interval(alarms, hours, 7);
  EXPECT_EQ(again.lo, i.lo);
  EXPECT_EQ(again.hi, i.hi);
  // Units all alike: nothing to vary.
  const auto same = ratio_interval({1, 1, 1}, {2, 2, 2}, 3);
  EXPECT_EQ(same.lo, 0.5);
  EXPECT_EQ(same.hi, 0.5);
  // Nothing to divide by: no value (a report shows "–").
  const auto none = ratio_interval({0, 0}, {0, 0}, 3);
  EXPECT_TRUE(std::isnan(none.value));
  EXPECT_TRUE(std::isnan(Interval{}.value));
  EXPECT_THROW(ratio_interval({1}, {1, 2}, 3), std::invalid_argument);
}
