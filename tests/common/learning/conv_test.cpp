#include "learning/conv.h"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace updraft;
using namespace updraft::learning;

namespace {

// 2 channels of 10 samples, 3 filters of 4 taps: 7 positions in 3 segments (of 3, 2 and 2
// positions: unequal on purpose), and 2 further inputs.
TanhConv small_network() {
  TanhConv c(2, 10, 3, 4, 3, 2);
  Rng rng(11);
  c.randomise(rng, 0.7, WeightInit::kUniformRange);
  return c;
}

Eigen::VectorXd series_of(std::size_t n, double phase) {
  Eigen::VectorXd x(static_cast<Eigen::Index>(n));
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = std::sin(0.7 * static_cast<double>(i) + phase);
  return x;
}

double squared_error(const TanhConv& c, const Eigen::VectorXd& x, const Eigen::VectorXd& e, double t) {
  const double d = t - c.output(x, e);
  return 0.5 * d * d;
}

}  // namespace

TEST(TanhConv, OneStepIsMinusEtaTimesTheGradientOfTheSquaredError) {
  // GIVEN a convolution with random weights and one sample
  const TanhConv c = small_network();
  const Eigen::VectorXd x = series_of(20, 0.3);
  const Eigen::Vector2d e(0.4, -1.1);
  const double t = 1.0, eta = 1e-3;
  // WHEN one backpropagation step is taken
  TanhConv stepped = c;
  stepped.train_sample(x, e, t, eta);
  // THEN every parameter (kernels, filter biases, pooled and extra weights, output bias)
  // moved by -eta dE/dp, the gradient taken by central differences
  const auto before = c.parameters(), after = stepped.parameters();
  ASSERT_EQ(before.size(), c.parameter_count());
  ASSERT_EQ(before.size(), 3u * 2 * 4 + 3 + (3 * 3 + 2) + 1);
  std::size_t moved = 0;
  for (std::size_t i = 0; i < before.size(); ++i) {
    auto up = before, down = before;
    const double h = 1e-6;
    up[i] += h;
    down[i] -= h;
    TanhConv cu = c, cd = c;
    cu.set_parameters(up);
    cd.set_parameters(down);
    const double grad = (squared_error(cu, x, e, t) - squared_error(cd, x, e, t)) / (2 * h);
    EXPECT_NEAR(after[i] - before[i], -eta * grad, 1e-11) << "parameter " << i;
    if (after[i] != before[i]) ++moved;
  }
  EXPECT_EQ(moved, before.size());
}

TEST(TanhConv, LearnsWhichWayASeriesEnds) {
  // GIVEN series that end high (target +1) or low (-1) after the same start
  TanhConv c(1, 12, 2, 3, 2, 0);
  Rng rng(3);
  c.randomise(rng, 0.5, WeightInit::kUniformRange);
  auto series = [](double end) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(12);
    for (int i = 6; i < 12; ++i) x(i) = end * (i - 5) / 6.0;
    return x;
  };
  const Eigen::VectorXd none(0);
  // WHEN trained on them
  for (int epoch = 0; epoch < 300; ++epoch) {
    c.train_sample(series(1.0), none, 1.0, 0.05);
    c.train_sample(series(-1.0), none, -1.0, 0.05);
  }
  // THEN it tells them apart, and one that ends a little lower still reads high
  EXPECT_GT(c.output(series(1.0), none), 0.8);
  EXPECT_LT(c.output(series(-1.0), none), -0.8);
  EXPECT_GT(c.output(series(0.8), none), 0.5);
}

TEST(TanhConv, ParametersRoundTripAndShapesAreChecked) {
  const TanhConv c = small_network();
  TanhConv copy(2, 10, 3, 4, 3, 2);
  copy.set_parameters(c.parameters());
  const Eigen::VectorXd x = series_of(20, 1.0);
  const Eigen::Vector2d e(0.1, 0.2);
  EXPECT_EQ(copy.output(x, e), c.output(x, e));
  EXPECT_THROW(copy.set_parameters(std::vector<double>(5, 0.0)), std::invalid_argument);
  EXPECT_THROW(c.output(series_of(19, 0.0), e), std::invalid_argument);
  EXPECT_THROW(c.output(x, Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(TanhConv(2, 10, 3, 11, 1, 0), std::invalid_argument);  // kernel longer than the series
  EXPECT_THROW(TanhConv(2, 10, 3, 4, 8, 0), std::invalid_argument);   // more segments than positions
  EXPECT_THROW(TanhConv(0, 10, 3, 4, 1, 0), std::invalid_argument);
}
