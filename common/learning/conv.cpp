#include "learning/conv.h"

#include <cmath>
#include <stdexcept>

namespace updraft::learning {

TanhConv::TanhConv(std::size_t channels, std::size_t length, std::size_t filters, std::size_t kernel, std::size_t pools,
                   std::size_t extra)
    : channels_(channels), length_(length), filters_(filters), kernel_(kernel), pools_(pools), extra_(extra) {
  if (channels < 1 || filters < 1 || kernel < 1 || pools < 1 || kernel > length || pools > length - kernel + 1)
    throw std::invalid_argument("TanhConv: the kernel and the segments must fit the series");
  w_ = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(filters), static_cast<Eigen::Index>(channels * kernel));
  b_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(filters));
  v_ = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(filters * pools + extra));
}

void TanhConv::randomise(Rng& rng, double range, WeightInit init) {
  const auto fan_in = static_cast<Eigen::Index>(channels_ * kernel_);
  for (Eigen::Index f = 0; f < w_.rows(); ++f)
    for (Eigen::Index j = 0; j < w_.cols(); ++j) w_(f, j) = initial_weight(rng, init, range, fan_in, w_.rows());
  for (Eigen::Index f = 0; f < b_.size(); ++f)
    b_(f) = init == WeightInit::kGlorotUniform ? 0.0 : initial_weight(rng, init, range, fan_in, w_.rows());
  for (Eigen::Index j = 0; j < v_.size(); ++j) v_(j) = initial_weight(rng, init, range, v_.size(), 1);
  c_ = init == WeightInit::kGlorotUniform ? 0.0 : initial_weight(rng, init, range, v_.size(), 1);
}

double TanhConv::forward(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& extra) const {
  if (static_cast<std::size_t>(x.size()) != channels_ * length_ || static_cast<std::size_t>(extra.size()) != extra_)
    throw std::invalid_argument("TanhConv: wrong number of inputs");
  const std::size_t n = positions();
  h_.resize(static_cast<Eigen::Index>(filters_), static_cast<Eigen::Index>(n));
  pooled_.setZero(static_cast<Eigen::Index>(filters_ * pools_));
  for (std::size_t f = 0; f < filters_; ++f) {
    for (std::size_t p = 0; p < n; ++p) {
      double a = b_(static_cast<Eigen::Index>(f));
      for (std::size_t c = 0; c < channels_; ++c)
        for (std::size_t k = 0; k < kernel_; ++k)
          a += w_(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c * kernel_ + k)) *
               x(static_cast<Eigen::Index>(c * length_ + p + k));
      const double h = std::tanh(a);
      h_(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(p)) = h;
      const std::size_t q = p * pools_ / n;  // its segment
      pooled_(static_cast<Eigen::Index>(f * pools_ + q)) += h;
    }
    for (std::size_t q = 0; q < pools_; ++q) {
      // Segment q holds the positions p with p * pools / n == q.
      const std::size_t first = (q * n + pools_ - 1) / pools_, last = ((q + 1) * n + pools_ - 1) / pools_;
      pooled_(static_cast<Eigen::Index>(f * pools_ + q)) /= static_cast<double>(last - first);
    }
  }
  double s = c_;
  for (std::size_t j = 0; j < filters_ * pools_; ++j) s += v_(static_cast<Eigen::Index>(j)) * pooled_(static_cast<Eigen::Index>(j));
  for (std::size_t j = 0; j < extra_; ++j) s += v_(static_cast<Eigen::Index>(filters_ * pools_ + j)) * extra(static_cast<Eigen::Index>(j));
  return std::tanh(s);
}

double TanhConv::output(const Eigen::Ref<const Eigen::VectorXd>& series, const Eigen::Ref<const Eigen::VectorXd>& extra) const {
  return forward(series, extra);
}

double TanhConv::train_sample(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& extra,
                              double target, double eta) {
  const double y = forward(x, extra);
  const double delta = (target - y) * (1.0 - y * y);
  const std::size_t n = positions(), fp = filters_ * pools_;
  // Through the old output weights to the pooled units, then to each tanh unit.
  for (std::size_t f = 0; f < filters_; ++f) {
    std::vector<double> seg_grad(pools_);
    for (std::size_t q = 0; q < pools_; ++q) {
      const std::size_t first = (q * n + pools_ - 1) / pools_, last = ((q + 1) * n + pools_ - 1) / pools_;
      seg_grad[q] = delta * v_(static_cast<Eigen::Index>(f * pools_ + q)) / static_cast<double>(last - first);
    }
    double db = 0.0;
    for (std::size_t p = 0; p < n; ++p) {
      const double h = h_(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(p));
      const double da = seg_grad[p * pools_ / n] * (1.0 - h * h);
      db += da;
      for (std::size_t c = 0; c < channels_; ++c)
        for (std::size_t k = 0; k < kernel_; ++k)
          w_(static_cast<Eigen::Index>(f), static_cast<Eigen::Index>(c * kernel_ + k)) +=
              eta * da * x(static_cast<Eigen::Index>(c * length_ + p + k));
    }
    b_(static_cast<Eigen::Index>(f)) += eta * db;
  }
  for (std::size_t j = 0; j < fp; ++j) v_(static_cast<Eigen::Index>(j)) += eta * delta * pooled_(static_cast<Eigen::Index>(j));
  for (std::size_t j = 0; j < extra_; ++j) v_(static_cast<Eigen::Index>(fp + j)) += eta * delta * extra(static_cast<Eigen::Index>(j));
  c_ += eta * delta;
  return y;
}

std::size_t TanhConv::parameter_count() const {
  return static_cast<std::size_t>(w_.size() + b_.size() + v_.size()) + 1;
}

std::vector<double> TanhConv::parameters() const {
  std::vector<double> p;
  p.reserve(parameter_count());
  for (Eigen::Index f = 0; f < w_.rows(); ++f)
    for (Eigen::Index j = 0; j < w_.cols(); ++j) p.push_back(w_(f, j));
  for (Eigen::Index f = 0; f < b_.size(); ++f) p.push_back(b_(f));
  for (Eigen::Index j = 0; j < v_.size(); ++j) p.push_back(v_(j));
  p.push_back(c_);
  return p;
}

void TanhConv::set_parameters(const std::vector<double>& p) {
  if (p.size() != parameter_count()) throw std::invalid_argument("TanhConv: wrong number of parameters");
  std::size_t i = 0;
  for (Eigen::Index f = 0; f < w_.rows(); ++f)
    for (Eigen::Index j = 0; j < w_.cols(); ++j) w_(f, j) = p[i++];
  for (Eigen::Index f = 0; f < b_.size(); ++f) b_(f) = p[i++];
  for (Eigen::Index j = 0; j < v_.size(); ++j) v_(j) = p[i++];
  c_ = p[i];
}

}  // namespace updraft::learning
