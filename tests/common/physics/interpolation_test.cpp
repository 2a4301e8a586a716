#include "physics/interpolation.h"

#include <gtest/gtest.h>

#include <stdexcept>

using updraft::physics::MonotoneCubic;

TEST(MonotoneCubic, PassesThroughKnotsAndIsExactOnLines) {
  MonotoneCubic f({0.0, 1.0, 2.0, 4.0}, {1.0, 3.0, 5.0, 9.0});
  EXPECT_DOUBLE_EQ(f(0.0), 1.0);
  EXPECT_DOUBLE_EQ(f(2.0), 5.0);
  EXPECT_DOUBLE_EQ(f(4.0), 9.0);
  EXPECT_NEAR(f(0.5), 2.0, 1e-12);
  EXPECT_NEAR(f(3.0), 7.0, 1e-12);
}

TEST(MonotoneCubic, NoOvershootOnAStep) {
  // A step that a natural cubic spline would overshoot.
  MonotoneCubic f({0, 1, 2, 3, 4}, {0, 0, 0, 1, 1});
  for (double x = 0.0; x <= 4.0; x += 0.01) {
    EXPECT_GE(f(x), -1e-12) << x;
    EXPECT_LE(f(x), 1.0 + 1e-12) << x;
  }
  double prev = f(0.0);
  for (double x = 0.01; x <= 4.0; x += 0.01) {
    EXPECT_GE(f(x), prev - 1e-12) << x;
    prev = f(x);
  }
}

TEST(MonotoneCubic, KeepsLocalExtremaAtKnots) {
  MonotoneCubic f({0, 1, 2}, {0, 1, 0});
  for (double x = 0.0; x <= 2.0; x += 0.01) EXPECT_LE(f(x), 1.0 + 1e-12);
}

TEST(MonotoneCubic, RejectsUnsortedX) {
  EXPECT_THROW(MonotoneCubic({0, 2, 1}, {0, 1, 2}), std::invalid_argument);
  EXPECT_THROW(MonotoneCubic({0}, {0}), std::invalid_argument);
}
