#pragma once
/// The experiment file (Protobuf text format, schema idl/experiment.proto): loaded,
/// validated once with messages naming the file, line and field, defaults filled in, and
/// turned into the models the sweep needs.

#include <optional>
#include <string>

#include <google/protobuf/message.h>
#include <vector>

#include "experiment.pb.h"
#include "learning/features.h"
#include "physics/glide.h"
#include "physics/sensors.h"

namespace updraft::experiment {

/// A validated experiment, ready to run.
struct ExperimentSpec {
  config::Experiment proto;  ///< as read, defaults filled in
  std::string source;        ///< experiment file path, for messages
  std::string polar_path;    ///< resolved against the experiment file's folder
  physics::Aircraft aircraft;
  physics::SensorNoise noise;
  learning::FeatureSpec features;
  std::vector<double> alpha_deg;  ///< sweep grid
  std::vector<double> w_eval_m_s; ///< control-set grid
  /// A detector-training experiment (its learned block): each source's scenario file,
  /// resolved against this file's folder.
  std::vector<std::string> learned_scenarios;

  const std::string& name() const { return proto.name(); }
  double alpha_rad(std::size_t i) const;
  std::uint32_t runs() const { return proto.sweep().runs(); }
  std::size_t total_runs() const { return alpha_deg.size() * runs(); }
  /// An experiment that trains a thermal detector (its learned block) rather than the
  /// paper's zone sweep.
  bool learned() const { return proto.has_learned(); }
};

/// Parses Protobuf text format into `message`: nullopt, or the first error as
/// "line:column: reason".
std::optional<std::string> parse_text_format(const std::string& text, google::protobuf::Message& message);

/// Reads and validates `path`. Throws InputError with one line naming what is wrong.
ExperimentSpec load_experiment(const std::string& path);
/// Same from text; `source` names it in messages, relative polar paths resolve in `base_dir`.
ExperimentSpec parse_experiment(const std::string& text, const std::string& source, const std::string& base_dir);

/// Evenly spaced grid min, min+step, ..., max; throws InputError (naming `what`) when
/// (max - min) is not a whole number of steps.
std::vector<double> make_grid(double min, double max, double step, const std::string& what);

}  // namespace updraft::experiment
