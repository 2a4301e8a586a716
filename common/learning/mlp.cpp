#include "learning/mlp.h"

#include <cmath>
#include <stdexcept>

namespace updraft::learning {

TanhMlp::TanhMlp(Eigen::Index inputs, Eigen::Index hidden)
    : w1_(Eigen::MatrixXd::Zero(hidden, inputs)), b1_(Eigen::VectorXd::Zero(hidden)), w2_(Eigen::VectorXd::Zero(hidden)) {}

TanhMlp::TanhMlp(Eigen::MatrixXd hidden_weights, Eigen::VectorXd hidden_bias, Eigen::VectorXd output_weights,
                 double output_bias)
    : w1_(std::move(hidden_weights)), b1_(std::move(hidden_bias)), w2_(std::move(output_weights)), b2_(output_bias) {
  if (b1_.size() != w1_.rows() || w2_.size() != w1_.rows())
    throw std::invalid_argument("TanhMlp: hidden bias and output weights must have one entry per hidden unit");
}

void TanhMlp::randomise(Rng& rng, double range, WeightInit init) {
  const bool glorot = init == WeightInit::kGlorotUniform;
  for (Eigen::Index r = 0; r < w1_.rows(); ++r)
    for (Eigen::Index c = 0; c < w1_.cols(); ++c) w1_(r, c) = initial_weight(rng, init, range, w1_.cols(), w1_.rows());
  for (Eigen::Index r = 0; r < b1_.size(); ++r) b1_(r) = glorot ? 0.0 : initial_weight(rng, init, range, w1_.cols(), w1_.rows());
  for (Eigen::Index r = 0; r < w2_.size(); ++r) w2_(r) = initial_weight(rng, init, range, w2_.size(), 1);
  b2_ = glorot ? 0.0 : initial_weight(rng, init, range, w2_.size(), 1);
}

double TanhMlp::output(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const Eigen::VectorXd h = (w1_ * x + b1_).array().tanh().matrix();
  return std::tanh(b2_ + w2_.dot(h));
}

double TanhMlp::train_sample(const Eigen::Ref<const Eigen::VectorXd>& x, double target, double eta) {
  h_ = (w1_ * x + b1_).array().tanh().matrix();
  const double y = std::tanh(b2_ + w2_.dot(h_));
  // E = (t - y)^2 / 2; the output's error signal, then the hidden units' through the old
  // output weights.
  const double delta_out = (target - y) * (1.0 - y * y);
  const Eigen::VectorXd delta_hidden = (delta_out * w2_.array() * (1.0 - h_.array().square())).matrix();
  w2_ += eta * delta_out * h_;
  b2_ += eta * delta_out;
  w1_.noalias() += eta * delta_hidden * x.transpose();
  b1_ += eta * delta_hidden;
  return y;
}

void TanhMlp::train(const Eigen::MatrixXd& x, const std::vector<double>& targets, const std::vector<std::uint32_t>& order,
                    double eta) {
  if (static_cast<std::size_t>(x.cols()) != targets.size())
    throw std::invalid_argument("TanhMlp::train: one target per sample");
  for (const auto s : order) train_sample(x.col(static_cast<Eigen::Index>(s)), targets[s], eta);
}

}  // namespace updraft::learning
