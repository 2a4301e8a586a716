#pragma once
/// A learned thermal detector's model: a tanh neuron, an MLP or a 1-D convolution over the
/// recent past (detection/learned_inputs.h), with its input scaling and the thresholds it
/// calls with. Stored in a Checkpoint of format version 3 (idl/model.proto).

#include <Eigen/Core>
#include <optional>

#include "learning/conv.h"
#include "learning/mlp.h"
#include "learning/neuron.h"

namespace updraft::learning {

enum class DetectorKind { kNeuron = 0, kMlp = 1, kConv = 2 };
/// "neuron", "mlp", "conv".
const char* detector_kind_name(DetectorKind k);

struct DetectorModel {
  DetectorKind kind = DetectorKind::kNeuron;
  Standardiser summary_scaling;  ///< one entry per summary input
  double series_span_s = 32.0;
  double series_step_s = 1.0;
  std::size_t series_channels = 2;
  Eigen::VectorXd series_mean;   ///< per channel
  Eigen::VectorXd series_scale;  ///< per channel
  TanhNeuron neuron;             ///< kNeuron
  std::optional<TanhMlp> mlp;    ///< kMlp
  std::optional<TanhConv> conv;  ///< kConv
  double rising_on = 0.5, rising_off = 0.0, sinking_below = -0.5;
  double label_w_m_s = 0.5;

  std::size_t summary_inputs() const { return static_cast<std::size_t>(summary_scaling.mean.size()); }
  std::size_t series_length() const;
  /// The output in (-1, 1) for raw inputs: the summary (summary_inputs values) and the series
  /// (series_channels x series_length, channel-major; unused but for kConv).
  double output(const Eigen::VectorXd& summary_raw, const Eigen::VectorXd& series_raw) const;
  /// The same for inputs already standardised.
  double output_scaled(const Eigen::Ref<const Eigen::VectorXd>& summary, const Eigen::Ref<const Eigen::VectorXd>& series) const;
  /// Standardises raw series in place (per channel).
  void scale_series(Eigen::Ref<Eigen::VectorXd> series) const;
};

}  // namespace updraft::learning
