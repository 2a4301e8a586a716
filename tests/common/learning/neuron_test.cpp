// The delta rule as the lock-step kernels compute it, checked against its definition
// (gradient descent on E = (t - y)^2 / 2), and the input standardisation.
#include "learning/neuron.h"

#include <gtest/gtest.h>

#include <cmath>

#include "learning/lockstep.h"
#include "learning/metrics.h"
#include "util/rng.h"

using namespace updraft;
using namespace updraft::learning;

namespace {

/// One block of `lanes` copies of the same samples (sample-per-column x).
LaneBlock block_of(const Eigen::MatrixXd& x, std::size_t lanes) {
  LaneBlock b(lanes, static_cast<std::size_t>(x.rows()), static_cast<std::size_t>(x.cols()));
  for (std::size_t s = 0; s < b.samples; ++s) {
    for (std::size_t i = 0; i < b.inputs; ++i) {
      for (std::size_t l = 0; l < lanes; ++l) b.at(s, i, l) = x(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(s));
    }
  }
  return b;
}

}  // namespace

TEST(DeltaRule, OneStepIsMinusTheNumericalGradientOfHalfSquaredError) {
  // GIVEN a neuron with random weights and one sample
  Rng rng(7);
  TanhNeuron n(5);
  n.randomise(rng, 0.5);
  Eigen::MatrixXd x(5, 1);
  x << 0.3, -1.2, 0.8, 2.0, -0.1;
  const double t = 1.0;
  const double eta = 1e-3;
  auto loss = [&](const TanhNeuron& m) {
    const double e = t - m.output(x.col(0));
    return 0.5 * e * e;
  };
  // WHEN the kernel takes one delta-rule step (8 lanes, all the same)
  LaneBlock b = block_of(x, 8);
  LaneNetwork net(8, 5);
  for (std::size_t l = 0; l < 8; ++l) {
    for (std::size_t i = 0; i < 5; ++i) net.w[i * 8 + l] = n.weights()(static_cast<Eigen::Index>(i));
    net.b[l] = n.bias();
  }
  train_lanes(default_isa(), b, LaneVector(8, t), net, {0}, eta);
  // THEN each weight moved by -eta * dE/dw_i, the gradient taken by central differences
  constexpr double h = 1e-6;
  for (Eigen::Index i = 0; i < 5; ++i) {
    Eigen::VectorXd wp = n.weights(), wm = n.weights();
    wp(i) += h;
    wm(i) -= h;
    const double grad = (loss(TanhNeuron(wp, n.bias())) - loss(TanhNeuron(wm, n.bias()))) / (2 * h);
    EXPECT_NEAR(net.w[static_cast<std::size_t>(i) * 8] - n.weights()(i), -eta * grad, 1e-10) << i;
  }
  const double grad_b = (loss(TanhNeuron(n.weights(), n.bias() + h)) - loss(TanhNeuron(n.weights(), n.bias() - h))) / (2 * h);
  EXPECT_NEAR(net.b[0] - n.bias(), -eta * grad_b, 1e-10);
}

TEST(DeltaRule, LearnsALinearlySeparableProblem) {
  // GIVEN points labelled by the sign of 2 x0 - x1 + 0.3, with margin
  Rng data(11);
  const int kN = 400;
  Eigen::MatrixXd x(3, kN);
  LaneVector t(static_cast<std::size_t>(kN) * 8);
  for (int i = 0; i < kN; ++i) {
    double s = 0;
    do {
      x(0, i) = data.uniform(-1, 1);
      x(1, i) = data.uniform(-1, 1);
      x(2, i) = data.uniform(-1, 1);  // irrelevant input
      s = 2 * x(0, i) - x(1, i) + 0.3;
    } while (std::abs(s) < 0.2);
    for (int l = 0; l < 8; ++l) t[static_cast<std::size_t>(i) * 8 + l] = s > 0 ? 1.0 : -1.0;
  }
  LaneBlock b = block_of(x, 8);
  LaneNetwork net(8, 3);
  Rng init(3);
  for (double& w : net.w) w = init.uniform(-0.1, 0.1);
  // WHEN trained for 200 epochs
  train_lanes(default_isa(), b, t, net, epoch_order(4, 200, kN), 0.05);
  // THEN every lane puts every sample on the right side, with the irrelevant input small
  LaneVector y;
  evaluate_lanes(default_isa(), b, net, y);
  for (int l = 0; l < 8; ++l) {
    int wrong = 0;
    for (int i = 0; i < kN; ++i) {
      wrong += misclassified(y[static_cast<std::size_t>(i) * 8 + l], t[static_cast<std::size_t>(i) * 8]) ? 1 : 0;
    }
    EXPECT_EQ(wrong, 0) << "lane " << l;
    EXPECT_LT(std::abs(net.w[2 * 8 + l]), std::abs(net.w[0 * 8 + l]) / 4) << "lane " << l;
  }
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
  EXPECT_EQ(x(1, 2), 0.0);  // exactly: a constant input maps to 0
  EXPECT_NEAR(x.row(0).mean(), 0.0, 1e-12);
  EXPECT_NEAR(x.row(0).squaredNorm() / 4, 1.0, 1e-12);
}
