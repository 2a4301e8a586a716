#include "learning/metrics.h"

#include <gtest/gtest.h>

using namespace updraft::learning;

TEST(RelativeError, PaperEquationFive) {
  EXPECT_DOUBLE_EQ(relative_error_pct(0.9, 1.0), -10.0);
  EXPECT_DOUBLE_EQ(relative_error_pct(-0.9, -1.0), -10.0);
  EXPECT_DOUBLE_EQ(relative_error_pct(0.0, 1.0), -100.0);
  EXPECT_DOUBLE_EQ(relative_error_pct(1.0, -1.0), -200.0);
}

TEST(Targets, StillAirCountsAsNotRising) {
  EXPECT_EQ(target_for(0.0), -1.0);
  EXPECT_EQ(target_for(1e-9), 1.0);
  EXPECT_TRUE(misclassified(0.0, 1.0));
  EXPECT_FALSE(misclassified(0.0, -1.0));
  EXPECT_TRUE(misclassified(0.1, -1.0));
}

TEST(Percentile, LinearBetweenOrderStatistics) {
  const std::vector<double> v{1, 2, 3, 4, 5};
  EXPECT_DOUBLE_EQ(percentile_sorted(v, 0), 1);
  EXPECT_DOUBLE_EQ(percentile_sorted(v, 50), 3);
  EXPECT_DOUBLE_EQ(percentile_sorted(v, 100), 5);
  EXPECT_DOUBLE_EQ(percentile_sorted(v, 25), 2);
  EXPECT_DOUBLE_EQ(percentile_sorted(v, 95), 4.8);
}

TEST(ZoneHull, CoversFlaggedPointsWithHalfStepCells) {
  const std::vector<double> w{-0.2, -0.1, 0.0, 0.1, 0.2, 0.3};
  const auto z = zone_hull(w, {false, true, false, true, false, false});
  ASSERT_TRUE(z.found);
  EXPECT_NEAR(z.lo_m_s, -0.15, 1e-12);
  EXPECT_NEAR(z.hi_m_s, 0.15, 1e-12);
  EXPECT_NEAR(z.width_m_s(), 0.3, 1e-12);
  EXPECT_NEAR(z.centre_m_s(), 0.0, 1e-12);
  EXPECT_FALSE(zone_hull(w, std::vector<bool>(6, false)).found);
  EXPECT_EQ(zone_hull(w, std::vector<bool>(6, false)).width_m_s(), 0.0);
}
