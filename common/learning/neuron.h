#pragma once
/// The paper's network: an input layer of unit transfer (inputs standardised) feeding one
/// output neuron y = tanh(w.x + b), trained with a teacher by the Widrow-Hoff delta rule
///   dw_i = eta (t - y) (1 - y^2) x_i,   db = eta (t - y) (1 - y^2),
/// which is gradient descent on E = (t - y)^2 / 2.

#include <Eigen/Core>

#include "util/rng.h"

namespace updraft::learning {

/// Per-input standardisation x' = (x - mean) / scale, fitted on the training set. An input
/// that is constant over the training set gets scale 1, so it maps to 0 and carries no
/// weight, instead of dividing by zero.
struct Standardiser {
  Eigen::VectorXd mean;
  Eigen::VectorXd scale;

  /// `samples`: one sample per column.
  static Standardiser fit(const Eigen::MatrixXd& samples);
  void apply_in_place(Eigen::MatrixXd& samples) const;
  Eigen::VectorXd apply(const Eigen::VectorXd& x) const;
};

class TanhNeuron {
 public:
  TanhNeuron() = default;
  explicit TanhNeuron(Eigen::Index inputs) : weights_(Eigen::VectorXd::Zero(inputs)) {}
  TanhNeuron(Eigen::VectorXd weights, double bias) : weights_(std::move(weights)), bias_(bias) {}

  /// Weights and bias uniform in [-range, range].
  void randomise(Rng& rng, double range);

  double output(const Eigen::Ref<const Eigen::VectorXd>& x) const { return std::tanh(weights_.dot(x) + bias_); }

  /// One delta-rule update towards target `t`; returns the output before the update.
  double delta_rule_step(const Eigen::Ref<const Eigen::VectorXd>& x, double t, double learning_rate);

  const Eigen::VectorXd& weights() const { return weights_; }
  double bias() const { return bias_; }
  Eigen::Index inputs() const { return weights_.size(); }

 private:
  Eigen::VectorXd weights_;
  double bias_ = 0.0;
};

struct TrainingSchedule {
  unsigned epochs = 1;
  double learning_rate = 0.01;
};

/// Online training: each epoch visits every sample once in a fresh order drawn from
/// `order_rng`. `samples` holds standardised inputs, one per column; `targets` is +-1.
/// Returns the mean squared error of the last epoch.
double train(TanhNeuron& neuron, const Eigen::MatrixXd& samples, const Eigen::VectorXd& targets,
             const TrainingSchedule& schedule, Rng& order_rng);

}  // namespace updraft::learning
