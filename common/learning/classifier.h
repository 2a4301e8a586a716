#pragma once
/// A trained detector: feature spec, input scaling and neuron, plus where it came from.
/// Stored as a Protobuf checkpoint (idl/model.proto) with a format version checked on load.

#include <cstdint>
#include <string>

#include "learning/features.h"
#include <optional>

#include "learning/detector_model.h"
#include "learning/mlp.h"
#include "learning/neuron.h"

namespace updraft::learning {

struct Classifier {
  FeatureSpec spec;
  Standardiser scaling;
  TanhNeuron neuron;           ///< the paper's network, unless
  std::optional<TanhMlp> mlp;  ///< a hidden layer was trained (then neuron is unused)

  /// Network output in (-1, 1) for one raw (unscaled) input vector.
  double output(const Eigen::VectorXd& raw_inputs) const { return output_scaled(scaling.apply(raw_inputs)); }
  /// The same for standardised inputs.
  double output_scaled(const Eigen::Ref<const Eigen::VectorXd>& x) const {
    return mlp ? mlp->output(x) : neuron.output(x);
  }
};

struct Provenance {
  std::string experiment_name;
  std::uint64_t sweep_seed = 0;
  double alpha_deg = 0.0;
  std::uint32_t run_index = 0;
  std::string selection;  ///< why this run was exported
};

struct Model {
  std::string model_id;  ///< content hash of the checkpoint, "m-" + 16 hex digits
  Classifier classifier;  ///< the paper's network (format versions 1 and 2)
  Provenance provenance;
  std::optional<DetectorModel> detector;  ///< a learned thermal detector (format version 3)
};

/// Version 1: the single neuron (weight, bias). Version 2: a hidden layer (hidden_units,
/// hidden_weight, hidden_bias; weight and bias are then the output unit's). A neuron is
/// still written as version 1, so its checkpoint's bytes do not change.
constexpr std::uint32_t kCheckpointFormatVersion = 1;
constexpr std::uint32_t kCheckpointFormatVersionMlp = 2;
/// Version 3: a learned thermal detector (learned; the classifier's fields unused).
constexpr std::uint32_t kCheckpointFormatVersionDetector = 3;

/// Fills model_id from the classifier's content and writes the checkpoint to `path`.
void save_checkpoint(Model& model, const std::string& path);
/// Throws InputError naming the file and field on a wrong format version, inconsistent
/// sizes or non-finite numbers.
Model load_checkpoint(const std::string& path);
/// The same from a checkpoint's bytes; `source` names it in messages.
Model parse_checkpoint(const std::string& bytes, const std::string& source);

}  // namespace updraft::learning
