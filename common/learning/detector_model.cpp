#include "learning/detector_model.h"

#include <cmath>
#include <stdexcept>

namespace updraft::learning {

const char* detector_kind_name(DetectorKind k) {
  switch (k) {
    case DetectorKind::kNeuron: return "neuron";
    case DetectorKind::kMlp: return "mlp";
    case DetectorKind::kConv: return "conv";
  }
  return "?";
}

std::size_t DetectorModel::series_length() const {
  return static_cast<std::size_t>(std::lround(series_span_s / series_step_s));
}

void DetectorModel::scale_series(Eigen::Ref<Eigen::VectorXd> x) const {
  const std::size_t n = series_length();
  if (static_cast<std::size_t>(x.size()) != series_channels * n) throw std::invalid_argument("DetectorModel: wrong series size");
  for (std::size_t c = 0; c < series_channels; ++c) {
    const double m = series_mean(static_cast<Eigen::Index>(c)), f = 1.0 / series_scale(static_cast<Eigen::Index>(c));
    for (std::size_t k = 0; k < n; ++k) x(static_cast<Eigen::Index>(c * n + k)) = (x(static_cast<Eigen::Index>(c * n + k)) - m) * f;
  }
}

double DetectorModel::output_scaled(const Eigen::Ref<const Eigen::VectorXd>& summary,
                                    const Eigen::Ref<const Eigen::VectorXd>& series) const {
  switch (kind) {
    case DetectorKind::kNeuron: return neuron.output(summary);
    case DetectorKind::kMlp: return mlp->output(summary);
    case DetectorKind::kConv: return conv->output(series, summary);
  }
  throw std::logic_error("DetectorModel: unknown kind");
}

double DetectorModel::output(const Eigen::VectorXd& summary_raw, const Eigen::VectorXd& series_raw) const {
  const Eigen::VectorXd s = summary_scaling.apply(summary_raw);
  if (kind != DetectorKind::kConv) return output_scaled(s, series_raw);
  Eigen::VectorXd x = series_raw;
  scale_series(x);
  return output_scaled(s, x);
}

}  // namespace updraft::learning
