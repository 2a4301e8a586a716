#include "physics/turbulence.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using updraft::physics::DrydenVertical;

TEST(DrydenVertical, HasTheRmsItWasGivenAndTheCorrelationTimeOfItsScale) {
  // GIVEN sigma 0.8 m/s, L 533 m at 20 m/s (L/V = 26.65 s), 0.1 s steps
  DrydenVertical g(0.8, 533.0, 20.0, 0.1, 7);
  const int n = 2'000'000;  // 200 000 s: about 7 500 correlation times
  std::vector<double> x(n);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    x[i] = g.next();
    sum += x[i];
    sum2 += x[i] * x[i];
  }
  const double mean = sum / n;
  const double var = sum2 / n - mean * mean;
  EXPECT_NEAR(std::sqrt(var), 0.8, 0.04);
  EXPECT_NEAR(mean, 0.0, 0.05);
  // Correlated over seconds, nearly independent after several L/V.
  auto corr = [&](int lag) {
    double s = 0;
    for (int i = 0; i + lag < n; ++i) s += (x[i] - mean) * (x[i + lag] - mean);
    return s / (n - lag) / var;
  };
  EXPECT_GT(corr(10), 0.9);    // 1 s
  EXPECT_LT(corr(2000), 0.05); // 200 s = 7.5 L/V
  // The Dryden vertical autocorrelation at lag tau: (1 - tau / (2 T)) exp(-tau / T), T = L/V;
  // at tau = T it is 0.5 / e = 0.184.
  EXPECT_NEAR(corr(267), 0.184, 0.05);
}

TEST(DrydenVertical, NoneWhenSigmaIsZeroAndRefusesNonsense) {
  DrydenVertical g(0.0, 533.0, 20.0, 0.1, 7);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(g.next(), 0.0);
  EXPECT_THROW(DrydenVertical(1.0, 0.0, 20.0, 0.1, 1), std::invalid_argument);
  EXPECT_THROW(DrydenVertical(1.0, 533.0, 20.0, -0.1, 1), std::invalid_argument);
  EXPECT_THROW(DrydenVertical(-1.0, 533.0, 20.0, 0.1, 1), std::invalid_argument);
}
