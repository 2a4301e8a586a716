#pragma once
/// A trained detector: feature spec, input scaling and neuron, plus where it came from.
/// Stored as a Protobuf checkpoint (idl/model.proto) with a format version checked on load.

#include <cstdint>
#include <string>

#include "learning/features.h"
#include "learning/neuron.h"

namespace updraft::learning {

struct Classifier {
  FeatureSpec spec;
  Standardiser scaling;
  TanhNeuron neuron;

  /// Network output in (-1, 1) for one raw (unscaled) input vector.
  double output(const Eigen::VectorXd& raw_inputs) const { return neuron.output(scaling.apply(raw_inputs)); }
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
  Classifier classifier;
  Provenance provenance;
};

constexpr std::uint32_t kCheckpointFormatVersion = 1;

/// Fills model_id from the classifier's content and writes the checkpoint to `path`.
void save_checkpoint(Model& model, const std::string& path);
/// Throws InputError naming the file and field on a wrong format version, inconsistent
/// sizes or non-finite numbers.
Model load_checkpoint(const std::string& path);

}  // namespace updraft::learning
