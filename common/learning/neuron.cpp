#include "learning/neuron.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include "learning/lockstep.h"

namespace updraft::learning {

double initial_weight(Rng& rng, WeightInit init, double range, Eigen::Index fan_in, Eigen::Index fan_out) {
  switch (init) {
    case WeightInit::kUniformRange: return rng.uniform(-range, range);
    case WeightInit::kNormal: return range * rng.normal();
    case WeightInit::kZero: return 0.0;
    case WeightInit::kGlorotUniform: {
      const double limit = std::sqrt(6.0 / static_cast<double>(fan_in + fan_out));
      return rng.uniform(-limit, limit);
    }
  }
  throw std::invalid_argument("initial_weight: unknown initialisation");
}

namespace {

/// Min-max: the centre and half-range of each input over the samples.
Standardiser fit_min_max(const Eigen::MatrixXd& samples) {
  Standardiser s;
  s.mean.resize(samples.rows());
  s.scale.resize(samples.rows());
  for (Eigen::Index i = 0; i < samples.rows(); ++i) {
    const double lo = samples.row(i).minCoeff(), hi = samples.row(i).maxCoeff();
    const double half = 0.5 * (hi - lo);
    const bool constant = !(half > 1e-12 * std::max(1.0, std::abs(lo)));
    s.mean(i) = constant ? samples(i, 0) : lo + half;
    s.scale(i) = constant ? 1.0 : half;
  }
  return s;
}

}  // namespace

Standardiser Standardiser::fit(const Eigen::MatrixXd& samples, InputScaling kind) {
  if (samples.cols() < 1) throw std::invalid_argument("Standardiser::fit: no samples");
  if (kind == InputScaling::kRaw) {
    Standardiser s;
    s.mean = Eigen::VectorXd::Zero(samples.rows());
    s.scale = Eigen::VectorXd::Ones(samples.rows());
    return s;
  }
  if (kind == InputScaling::kMinMax) return fit_min_max(samples);
  const Eigen::Index rows = samples.rows(), n = samples.cols();
  // Per input, plain sums over the samples in order (walking the matrix column by column,
  // which is the order in memory, with one running sum per input).
  std::vector<double> sum(static_cast<std::size_t>(rows), 0.0), sq(static_cast<std::size_t>(rows), 0.0);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double* x = samples.data() + j * rows;
    for (Eigen::Index i = 0; i < rows; ++i) sum[static_cast<std::size_t>(i)] += x[i];
  }
  Standardiser s;
  s.mean.resize(rows);
  s.scale.resize(rows);
  for (Eigen::Index i = 0; i < rows; ++i) s.mean(i) = sum[static_cast<std::size_t>(i)] / static_cast<double>(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double* x = samples.data() + j * rows;
    for (Eigen::Index i = 0; i < rows; ++i) {
      const double d = x[i] - s.mean(i);
      sq[static_cast<std::size_t>(i)] += d * d;
    }
  }
  for (Eigen::Index i = 0; i < rows; ++i) {
    double scale = std::sqrt(sq[static_cast<std::size_t>(i)] / static_cast<double>(n));
    // Relative threshold: a feature whose spread is rounding noise counts as constant.
    if (!(scale > 1e-12 * std::max(1.0, std::abs(s.mean(i))))) {
      scale = 1.0;
      // Truly constant (every value the same bits): its own value as the mean, so that it
      // maps to exactly 0 rather than to the rounding error of a sum (the kernels then
      // leave it out of their arithmetic).
      bool same = true;
      for (Eigen::Index j = 1; j < n && same; ++j) same = samples(i, j) == samples(i, 0);
      if (same) s.mean(i) = samples(i, 0);
    }
    s.scale(i) = scale;
  }
  return s;
}

void Standardiser::apply_in_place(Eigen::MatrixXd& samples) const {
  for (Eigen::Index i = 0; i < samples.rows(); ++i) {
    const double m = mean(i), f = factor(i);
    for (Eigen::Index j = 0; j < samples.cols(); ++j) samples(i, j) = (samples(i, j) - m) * f;
  }
}

Eigen::VectorXd Standardiser::apply(const Eigen::VectorXd& x) const {
  Eigen::VectorXd out(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) out(i) = (x(i) - mean(i)) * factor(i);
  return out;
}

void TanhNeuron::randomise(Rng& rng, double range, WeightInit init) {
  for (Eigen::Index i = 0; i < weights_.size(); ++i) weights_(i) = initial_weight(rng, init, range, weights_.size(), 1);
  bias_ = init == WeightInit::kGlorotUniform ? 0.0 : initial_weight(rng, init, range, weights_.size(), 1);
}

double TanhNeuron::output(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  if (x.size() != weights_.size()) throw std::invalid_argument("TanhNeuron::output: wrong number of inputs");
  const Eigen::VectorXd contiguous = x;
  return neuron_output(weights_.data(), bias_, contiguous.data(), static_cast<std::size_t>(weights_.size()));
}

}  // namespace updraft::learning
