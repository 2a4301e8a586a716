#pragma once
/// A small network that looks at time series: a 1-D convolution in time (F filters, each K
/// samples long across C channels) with tanh units, averaged over P equal segments of the
/// series, then one tanh output that also sees S further inputs (the summary ones). Trained
/// like the paper's neuron, by gradient descent on (t - y)^2 / 2, one sample at a time
/// (backpropagation through the pooling and the convolution). Inputs standardised.

#include <Eigen/Core>

#include "learning/neuron.h"
#include "util/rng.h"

namespace updraft::learning {

class TanhConv {
 public:
  TanhConv() = default;
  /// `length` samples per channel; the convolution's valid positions (length - kernel + 1)
  /// are split into `pools` segments. Throws std::invalid_argument where that does not fit.
  TanhConv(std::size_t channels, std::size_t length, std::size_t filters, std::size_t kernel, std::size_t pools,
           std::size_t extra);

  /// Kernels (filter, channel, tap), filter biases, output weights (pooled by filter and
  /// segment, then the extra inputs), output bias, in that order, each drawn by `init`.
  void randomise(Rng& rng, double range, WeightInit init);
  /// `series`: channel-major (c * length + k); `extra`: the further inputs.
  double output(const Eigen::Ref<const Eigen::VectorXd>& series, const Eigen::Ref<const Eigen::VectorXd>& extra) const;
  /// One gradient step; the output before it.
  double train_sample(const Eigen::Ref<const Eigen::VectorXd>& series, const Eigen::Ref<const Eigen::VectorXd>& extra,
                      double target, double eta);

  std::size_t channels() const { return channels_; }
  std::size_t length() const { return length_; }
  std::size_t filters() const { return filters_; }
  std::size_t kernel() const { return kernel_; }
  std::size_t pools() const { return pools_; }
  std::size_t extra() const { return extra_; }
  /// Every parameter in randomise()'s order (for checkpoints), and back.
  std::vector<double> parameters() const;
  void set_parameters(const std::vector<double>& p);
  std::size_t parameter_count() const;

 private:
  std::size_t positions() const { return length_ - kernel_ + 1; }
  /// Forward pass into the scratch buffers; returns the output.
  double forward(const Eigen::Ref<const Eigen::VectorXd>& series, const Eigen::Ref<const Eigen::VectorXd>& extra) const;
  std::size_t channels_ = 0, length_ = 0, filters_ = 0, kernel_ = 0, pools_ = 0, extra_ = 0;
  Eigen::MatrixXd w_;   ///< filters x (channels * kernel)
  Eigen::VectorXd b_;   ///< per filter
  Eigen::VectorXd v_;   ///< filters * pools, then extra
  double c_ = 0.0;      ///< output bias
  mutable Eigen::MatrixXd h_;       ///< scratch: filters x positions (tanh units)
  mutable Eigen::VectorXd pooled_;  ///< scratch: filters * pools
};

}  // namespace updraft::learning
