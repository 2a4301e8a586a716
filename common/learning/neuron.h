#pragma once
/// The paper's network: an input layer of unit transfer (inputs standardised) feeding one
/// output neuron y = tanh(w.x + b), trained with a teacher by the Widrow-Hoff delta rule
///   dw_i = eta (t - y) (1 - y^2) x_i,   db = eta (t - y) (1 - y^2),
/// which is gradient descent on E = (t - y)^2 / 2. Training runs in lock-step kernels
/// (lockstep.h); this is the trained model, computing its output with the same arithmetic.

#include <Eigen/Core>

#include "util/rng.h"

namespace updraft::learning {

/// Per-input standardisation x' = (x - mean) * (1 / scale), fitted on the training set: mean
/// and population standard deviation, each a plain sum over the samples in order (the same
/// bits on every host; a multiplication by the reciprocal, not a division per value). An
/// input that is constant over the training set gets scale 1, so it maps to 0 and carries no
/// weight, instead of dividing by zero.
/// How inputs are scaled before the network (values match config::Network::InputScaling).
enum class InputScaling { kStandardised = 0, kRaw = 1, kMinMax = 2 };

/// How initial weights are drawn (values match config::Network::WeightInit).
enum class WeightInit { kUniformRange = 0, kNormal = 1, kZero = 2, kGlorotUniform = 3 };

/// Draws one initial weight of a layer with `fan_in` inputs and `fan_out` outputs.
double initial_weight(Rng& rng, WeightInit init, double range, Eigen::Index fan_in, Eigen::Index fan_out);

struct Standardiser {
  Eigen::VectorXd mean;
  Eigen::VectorXd scale;

  /// 1 / scale(i), the factor every value of input i is multiplied by.
  double factor(Eigen::Index i) const { return 1.0 / scale(i); }

  /// `samples`: one sample per column. Standardised: as above. Raw: mean 0, scale 1 (the
  /// inputs as they are). Min-max: centre (min + max) / 2 and half-range (max - min) / 2,
  /// so that the training range maps onto [-1, 1]; a constant input maps to 0 either way.
  static Standardiser fit(const Eigen::MatrixXd& samples, InputScaling kind = InputScaling::kStandardised);
  void apply_in_place(Eigen::MatrixXd& samples) const;
  Eigen::VectorXd apply(const Eigen::VectorXd& x) const;
};

class TanhNeuron {
 public:
  TanhNeuron() = default;
  explicit TanhNeuron(Eigen::Index inputs) : weights_(Eigen::VectorXd::Zero(inputs)) {}
  TanhNeuron(Eigen::VectorXd weights, double bias) : weights_(std::move(weights)), bias_(bias) {}

  /// Weights, then the bias, each drawn by `init` (default uniform in [-range, range]), in
  /// input order.
  void randomise(Rng& rng, double range, WeightInit init = WeightInit::kUniformRange);

  /// tanh(b + w.x) with the lock-step kernels' arithmetic (learning::neuron_output).
  double output(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  const Eigen::VectorXd& weights() const { return weights_; }
  double bias() const { return bias_; }
  Eigen::Index inputs() const { return weights_.size(); }

 private:
  Eigen::VectorXd weights_;
  double bias_ = 0.0;
};

}  // namespace updraft::learning
