#include "learning/neuron.h"

#include <gtest/gtest.h>

#include "learning/metrics.h"
#include "util/rng.h"

using namespace updraft;
using namespace updraft::learning;

TEST(DeltaRule, UpdateIsMinusTheNumericalGradientOfHalfSquaredError) {
  // GIVEN a neuron with random weights and one sample
  Rng rng(7);
  TanhNeuron n(5);
  n.randomise(rng, 0.5);
  Eigen::VectorXd x(5);
  x << 0.3, -1.2, 0.8, 2.0, -0.1;
  const double t = 1.0;
  const double eta = 1e-3;
  auto loss = [&](const TanhNeuron& m) {
    const double e = t - m.output(x);
    return 0.5 * e * e;
  };
  // WHEN one delta-rule step is taken
  TanhNeuron stepped = n;
  stepped.delta_rule_step(x, t, eta);
  // THEN each weight moved by -eta * dE/dw_i, the gradient taken by central differences
  constexpr double h = 1e-6;
  for (Eigen::Index i = 0; i < 5; ++i) {
    Eigen::VectorXd wp = n.weights(), wm = n.weights();
    wp(i) += h;
    wm(i) -= h;
    const double grad = (loss(TanhNeuron(wp, n.bias())) - loss(TanhNeuron(wm, n.bias()))) / (2 * h);
    EXPECT_NEAR(stepped.weights()(i) - n.weights()(i), -eta * grad, 1e-10) << i;
  }
  const double grad_b = (loss(TanhNeuron(n.weights(), n.bias() + h)) - loss(TanhNeuron(n.weights(), n.bias() - h))) / (2 * h);
  EXPECT_NEAR(stepped.bias() - n.bias(), -eta * grad_b, 1e-10);
}

TEST(DeltaRule, LearnsALinearlySeparableProblem) {
  // GIVEN points labelled by the sign of 2 x0 - x1 + 0.3, with margin
  Rng data(11);
  const int kN = 400;
  Eigen::MatrixXd x(3, kN);
  Eigen::VectorXd t(kN);
  for (int i = 0; i < kN; ++i) {
    double s = 0;
    do {
      x(0, i) = data.uniform(-1, 1);
      x(1, i) = data.uniform(-1, 1);
      x(2, i) = data.uniform(-1, 1);  // irrelevant input
      s = 2 * x(0, i) - x(1, i) + 0.3;
    } while (std::abs(s) < 0.2);
    t(i) = s > 0 ? 1.0 : -1.0;
  }
  TanhNeuron n(3);
  Rng init(3), order(4);
  n.randomise(init, 0.1);
  // WHEN trained
  const double mse = train(n, x, t, {200, 0.05}, order);
  // THEN every sample is on the right side and the error is small
  int wrong = 0;
  for (int i = 0; i < kN; ++i) wrong += misclassified(n.output(x.col(i)), t(i)) ? 1 : 0;
  EXPECT_EQ(wrong, 0);
  EXPECT_LT(mse, 0.05);
  EXPECT_LT(std::abs(n.weights()(2)), std::abs(n.weights()(0)) / 4);
}

TEST(DeltaRule, SameSeedsSameWeights) {
  Eigen::MatrixXd x = Eigen::MatrixXd::Random(4, 50);
  Eigen::VectorXd t = x.row(0).transpose().unaryExpr([](double v) { return v > 0 ? 1.0 : -1.0; });
  auto trained = [&] {
    TanhNeuron n(4);
    Rng init(5), order(6);
    n.randomise(init, 0.1);
    train(n, x, t, {10, 0.01}, order);
    return n;
  };
  EXPECT_EQ(trained().weights(), trained().weights());
}

TEST(Standardiser, ConstantInputsMapToZero) {
  Eigen::MatrixXd x(2, 4);
  x << 1, 2, 3, 4,  //
      5, 5, 5, 5;
  const auto s = Standardiser::fit(x);
  EXPECT_DOUBLE_EQ(s.mean(0), 2.5);
  EXPECT_DOUBLE_EQ(s.scale(0), std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(s.scale(1), 1.0);
  s.apply_in_place(x);
  EXPECT_DOUBLE_EQ(x(1, 2), 0.0);
  EXPECT_NEAR(x.row(0).mean(), 0.0, 1e-12);
}
