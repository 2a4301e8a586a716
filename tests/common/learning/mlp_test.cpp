#include "learning/mlp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "learning/classifier.h"
#include "support/subprocess.h"
#include "util/error.h"

using namespace updraft;
using namespace updraft::learning;

namespace {

double squared_error(const TanhMlp& m, const Eigen::VectorXd& x, double t) {
  const double e = t - m.output(x);
  return 0.5 * e * e;
}

}  // namespace

TEST(TanhMlp, OneStepIsMinusEtaTimesTheGradientOfTheSquaredError) {
  // GIVEN a 3-4-1 network with random weights and one sample
  TanhMlp m(3, 4);
  Rng rng(5);
  m.randomise(rng, 0.8);
  const Eigen::Vector3d x(0.3, -1.2, 0.7);
  const double t = 1.0, eta = 1e-3;
  // WHEN one backpropagation step is taken
  TanhMlp stepped = m;
  stepped.train_sample(x, t, eta);
  // THEN every parameter moved by -eta dE/dp, the gradient taken by central differences
  auto check = [&](auto get, auto set, const char* what) {
    TanhMlp up = m, down = m;
    const double h = 1e-6;
    set(up, get(m) + h);
    set(down, get(m) - h);
    const double grad = (squared_error(up, x, t) - squared_error(down, x, t)) / (2 * h);
    EXPECT_NEAR(get(stepped) - get(m), -eta * grad, 1e-10) << what;
  };
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 3; ++c)
      check([&](const TanhMlp& n) { return n.hidden_weights()(r, c); },
            [&](TanhMlp& n, double v) {
              Eigen::MatrixXd w = n.hidden_weights();
              w(r, c) = v;
              n = TanhMlp(w, n.hidden_bias(), n.output_weights(), n.output_bias());
            },
            "hidden weight");
    check([&](const TanhMlp& n) { return n.hidden_bias()(r); },
          [&](TanhMlp& n, double v) {
            Eigen::VectorXd b = n.hidden_bias();
            b(r) = v;
            n = TanhMlp(n.hidden_weights(), b, n.output_weights(), n.output_bias());
          },
          "hidden bias");
    check([&](const TanhMlp& n) { return n.output_weights()(r); },
          [&](TanhMlp& n, double v) {
            Eigen::VectorXd w = n.output_weights();
            w(r) = v;
            n = TanhMlp(n.hidden_weights(), n.hidden_bias(), w, n.output_bias());
          },
          "output weight");
  }
  check([&](const TanhMlp& n) { return n.output_bias(); },
        [&](TanhMlp& n, double v) { n = TanhMlp(n.hidden_weights(), n.hidden_bias(), n.output_weights(), v); },
        "output bias");
}

TEST(TanhMlp, LearnsXorWhichNoSingleNeuronCan) {
  // XOR of the signs: no line separates it, one hidden layer does.
  Eigen::MatrixXd x(2, 4);
  x << -1, -1, 1, 1, -1, 1, -1, 1;
  const std::vector<double> t = {-0.9, 0.9, 0.9, -0.9};
  TanhMlp m(2, 4);
  Rng rng(11);
  m.randomise(rng, 0.5);
  std::vector<std::uint32_t> order;
  for (int e = 0; e < 3000; ++e)
    for (std::uint32_t s = 0; s < 4; ++s) order.push_back(s);
  m.train(x, t, order, 0.1);
  for (int s = 0; s < 4; ++s) EXPECT_NEAR(m.output(x.col(s)), t[static_cast<std::size_t>(s)], 0.1) << s;
}

TEST(TanhMlp, CheckpointRoundTripsAndANeuronStaysVersionOne) {
  updraft::test::TempDir tmp;
  Model model;
  model.classifier.spec.features = {Feature::kVerticalSpeed, Feature::kFlightPathAngle};
  model.classifier.spec.window = 2;
  model.classifier.scaling.mean = Eigen::Vector4d(0.1, 0.2, 0.3, 0.4);
  model.classifier.scaling.scale = Eigen::Vector4d(1.0, 2.0, 3.0, 4.0);
  TanhMlp mlp(4, 3);
  Rng rng(3);
  mlp.randomise(rng, 0.5);
  model.classifier.mlp = mlp;
  const std::string path = tmp.path() + "/mlp.pb";
  save_checkpoint(model, path);
  const auto back = load_checkpoint(path);
  ASSERT_TRUE(back.classifier.mlp);
  EXPECT_EQ(back.classifier.mlp->hidden_weights(), mlp.hidden_weights());
  EXPECT_EQ(back.classifier.mlp->hidden_bias(), mlp.hidden_bias());
  EXPECT_EQ(back.classifier.mlp->output_weights(), mlp.output_weights());
  EXPECT_EQ(back.classifier.mlp->output_bias(), mlp.output_bias());
  const Eigen::Vector4d raw(0.5, -0.1, 0.2, 0.9);
  EXPECT_EQ(back.classifier.output(raw), model.classifier.output(raw));
  EXPECT_EQ(back.model_id, model.model_id);
  // A single neuron is still format version 1 (its bytes as before).
  Model neuron = model;
  neuron.classifier.mlp.reset();
  neuron.classifier.neuron = TanhNeuron(Eigen::Vector4d(0.1, 0.2, 0.3, 0.4), 0.05);
  save_checkpoint(neuron, tmp.path() + "/neuron.pb");
  EXPECT_FALSE(load_checkpoint(tmp.path() + "/neuron.pb").classifier.mlp);
}
