#include "learning/neuron.h"

#include <numeric>
#include <stdexcept>
#include <vector>

namespace updraft::learning {

Standardiser Standardiser::fit(const Eigen::MatrixXd& samples) {
  if (samples.cols() < 1) throw std::invalid_argument("Standardiser::fit: no samples");
  Standardiser s;
  s.mean = samples.rowwise().mean();
  const Eigen::MatrixXd centred = samples.colwise() - s.mean;
  s.scale = (centred.array().square().rowwise().sum() / static_cast<double>(samples.cols())).sqrt().matrix();
  for (Eigen::Index i = 0; i < s.scale.size(); ++i) {
    // Relative threshold: a feature whose spread is rounding noise counts as constant.
    if (!(s.scale(i) > 1e-12 * std::max(1.0, std::abs(s.mean(i))))) s.scale(i) = 1.0;
  }
  return s;
}

void Standardiser::apply_in_place(Eigen::MatrixXd& samples) const {
  samples = (samples.colwise() - mean).array().colwise() / scale.array();
}

Eigen::VectorXd Standardiser::apply(const Eigen::VectorXd& x) const {
  return ((x - mean).array() / scale.array()).matrix();
}

void TanhNeuron::randomise(Rng& rng, double range) {
  for (Eigen::Index i = 0; i < weights_.size(); ++i) weights_(i) = rng.uniform(-range, range);
  bias_ = rng.uniform(-range, range);
}

double TanhNeuron::delta_rule_step(const Eigen::Ref<const Eigen::VectorXd>& x, double t, double learning_rate) {
  const double y = output(x);
  const double step = learning_rate * (t - y) * (1.0 - y * y);
  weights_ += step * x;
  bias_ += step;
  return y;
}

double train(TanhNeuron& neuron, const Eigen::MatrixXd& samples, const Eigen::VectorXd& targets,
             const TrainingSchedule& schedule, Rng& order_rng) {
  if (samples.cols() != targets.size() || samples.rows() != neuron.inputs()) {
    throw std::invalid_argument("train: samples, targets and neuron sizes disagree");
  }
  const auto n = static_cast<std::size_t>(samples.cols());
  std::vector<std::size_t> order(n);
  double last_mse = 0.0;
  for (unsigned epoch = 0; epoch < schedule.epochs; ++epoch) {
    std::iota(order.begin(), order.end(), 0);
    // Fisher-Yates with our own draws, so the order is the same on every platform.
    for (std::size_t i = n; i > 1; --i) std::swap(order[i - 1], order[order_rng.below(i)]);
    double sse = 0.0;
    for (std::size_t idx : order) {
      const auto col = static_cast<Eigen::Index>(idx);
      const double t = targets(col);
      const double y = neuron.delta_rule_step(samples.col(col), t, schedule.learning_rate);
      sse += (t - y) * (t - y);
    }
    last_mse = sse / static_cast<double>(n);
  }
  return last_mse;
}

}  // namespace updraft::learning
