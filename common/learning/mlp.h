#pragma once
/// The paper's "more complex network": one hidden layer of tanh units before the tanh
/// output, trained by backpropagation of the squared error, sample by sample (the delta
/// rule generalised), on standardised inputs like the single neuron.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "learning/neuron.h"
#include "util/rng.h"

namespace updraft::learning {

class TanhMlp {
 public:
  TanhMlp() = default;
  TanhMlp(Eigen::Index inputs, Eigen::Index hidden);
  TanhMlp(Eigen::MatrixXd hidden_weights, Eigen::VectorXd hidden_bias, Eigen::VectorXd output_weights, double output_bias);

  /// Hidden weights (row by row), hidden biases, output weights, output bias, each drawn by
  /// `init` (default uniform in [-range, range]; Glorot: per layer, biases 0), in that order.
  void randomise(Rng& rng, double range, WeightInit init = WeightInit::kUniformRange);
  /// tanh(b2 + w2 . tanh(W1 x + b1)) for standardised inputs x.
  double output(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// One gradient step on (x, target) with learning rate eta; returns the output before it.
  double train_sample(const Eigen::Ref<const Eigen::VectorXd>& x, double target, double eta);
  /// Epochs over the columns of `x` in `order` (epochs x samples indices, as the lock-step
  /// training visits them).
  void train(const Eigen::MatrixXd& x, const std::vector<double>& targets, const std::vector<std::uint32_t>& order,
             double eta);

  Eigen::Index inputs() const { return w1_.cols(); }
  Eigen::Index hidden() const { return w1_.rows(); }
  const Eigen::MatrixXd& hidden_weights() const { return w1_; }
  const Eigen::VectorXd& hidden_bias() const { return b1_; }
  const Eigen::VectorXd& output_weights() const { return w2_; }
  double output_bias() const { return b2_; }

 private:
  Eigen::MatrixXd w1_;  ///< hidden x inputs
  Eigen::VectorXd b1_;
  Eigen::VectorXd w2_;
  double b2_ = 0.0;
  Eigen::VectorXd h_;   ///< scratch: hidden activations
};

}  // namespace updraft::learning
