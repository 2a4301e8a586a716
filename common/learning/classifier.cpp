#include "learning/classifier.h"

#include <fmt/format.h>

#include <cmath>
#include <tuple>
#include <fstream>
#include <sstream>

#include "model.pb.h"
#include "util/error.h"
#include "util/rng.h"

namespace updraft::learning {
namespace {

static_assert(static_cast<int>(Feature::kAirspeed) == config::AIRSPEED);
static_assert(static_cast<int>(Feature::kFlightPathAngle) == config::FLIGHT_PATH_ANGLE);

model::Checkpoint to_proto(const Model& m) {
  model::Checkpoint c;
  const auto& mlp = m.classifier.mlp;
  c.set_format_version(mlp ? kCheckpointFormatVersionMlp : kCheckpointFormatVersion);
  c.set_model_id(m.model_id);
  for (Feature f : m.classifier.spec.features) c.add_feature(static_cast<config::Feature>(f));
  c.set_window(m.classifier.spec.window);
  const auto& s = m.classifier.scaling;
  for (Eigen::Index i = 0; i < s.mean.size(); ++i) {
    c.add_input_mean(s.mean(i));
    c.add_input_scale(s.scale(i));
  }
  if (mlp) {
    c.set_hidden_units(static_cast<std::uint32_t>(mlp->hidden()));
    for (Eigen::Index r = 0; r < mlp->hidden(); ++r)
      for (Eigen::Index i = 0; i < mlp->inputs(); ++i) c.add_hidden_weight(mlp->hidden_weights()(r, i));
    for (Eigen::Index r = 0; r < mlp->hidden(); ++r) c.add_hidden_bias(mlp->hidden_bias()(r));
    for (Eigen::Index r = 0; r < mlp->hidden(); ++r) c.add_weight(mlp->output_weights()(r));
    c.set_bias(mlp->output_bias());
  } else {
    const auto& w = m.classifier.neuron.weights();
    for (Eigen::Index i = 0; i < w.size(); ++i) c.add_weight(w(i));
    c.set_bias(m.classifier.neuron.bias());
  }
  auto* p = c.mutable_provenance();
  p->set_experiment_name(m.provenance.experiment_name);
  p->set_sweep_seed(m.provenance.sweep_seed);
  p->set_alpha_deg(m.provenance.alpha_deg);
  p->set_run_index(m.provenance.run_index);
  p->set_software_version(UPDRAFT_VERSION);
  p->set_selection(m.provenance.selection);
  return c;
}

std::string content_id(model::Checkpoint c) {
  c.clear_model_id();
  std::string bytes;
  c.SerializeToString(&bytes);
  return fmt::format("m-{:016x}", name_key(bytes));
}

}  // namespace

void save_checkpoint(Model& model, const std::string& path) {
  model.model_id.clear();
  auto proto = to_proto(model);
  model.model_id = content_id(proto);
  proto.set_model_id(model.model_id);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out || !proto.SerializeToOstream(&out)) throw InputError(fmt::format("{}: cannot write checkpoint", path));
}

Model load_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open model checkpoint", path));
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return parse_checkpoint(bytes.str(), path);
}

Model parse_checkpoint(const std::string& bytes, const std::string& path) {
  model::Checkpoint c;
  if (!c.ParseFromString(bytes)) throw InputError(fmt::format("{}: not a model checkpoint (Protobuf parse failed)", path));
  if (c.format_version() != kCheckpointFormatVersion && c.format_version() != kCheckpointFormatVersionMlp) {
    throw InputError(fmt::format("{}: format_version {} is not supported (this build reads {} and {})", path,
                                 c.format_version(), kCheckpointFormatVersion, kCheckpointFormatVersionMlp));
  }
  const bool with_hidden = c.format_version() == kCheckpointFormatVersionMlp;
  if (with_hidden != (c.hidden_units() > 0))
    throw InputError(fmt::format("{}: field hidden_units is {} in a format_version {} checkpoint (version 2 needs > 0, "
                                 "version 1 none)", path, c.hidden_units(), c.format_version()));
  if (c.hidden_units() > 4096) throw InputError(fmt::format("{}: field hidden_units {} is over 4096", path, c.hidden_units()));
  Model m;
  m.model_id = c.model_id();
  if (c.feature_size() == 0) throw InputError(fmt::format("{}: field feature is empty", path));
  for (int f : c.feature()) {
    if (f < config::AIRSPEED || f > config::FLIGHT_PATH_ANGLE) {
      throw InputError(fmt::format("{}: field feature: value {} is not a known feature (1..8)", path, f));
    }
    m.classifier.spec.features.push_back(static_cast<Feature>(f));
  }
  if (c.window() < 1) throw InputError(fmt::format("{}: field window must be >= 1", path));
  m.classifier.spec.window = c.window();
  const auto n = static_cast<int>(m.classifier.spec.input_count());
  const int h = static_cast<int>(c.hidden_units());
  for (auto [name, size, need] :
       {std::tuple{"input_mean", c.input_mean_size(), n}, std::tuple{"input_scale", c.input_scale_size(), n},
        std::tuple{"weight", c.weight_size(), with_hidden ? h : n}, std::tuple{"hidden_weight", c.hidden_weight_size(), h * n},
        std::tuple{"hidden_bias", c.hidden_bias_size(), h}}) {
    if (size != need) {
      throw InputError(fmt::format("{}: field {} has {} values, the network needs {}", path, name, size, need));
    }
  }
  auto check_finite = [&](const char* name, double v, int i) {
    if (!std::isfinite(v)) throw InputError(fmt::format("{}: field {}[{}] is not finite", path, name, i));
  };
  auto& cl = m.classifier;
  cl.scaling.mean.resize(n);
  cl.scaling.scale.resize(n);
  Eigen::VectorXd w(with_hidden ? h : n);
  for (int i = 0; i < w.size(); ++i) {
    check_finite("weight", c.weight(i), i);
    w(i) = c.weight(i);
  }
  for (int i = 0; i < n; ++i) {
    check_finite("input_mean", c.input_mean(i), i);
    check_finite("input_scale", c.input_scale(i), i);
    if (!(c.input_scale(i) > 0.0)) throw InputError(fmt::format("{}: field input_scale[{}] must be > 0", path, i));
    cl.scaling.mean(i) = c.input_mean(i);
    cl.scaling.scale(i) = c.input_scale(i);
  }
  check_finite("bias", c.bias(), 0);
  if (with_hidden) {
    Eigen::MatrixXd w1(h, n);
    Eigen::VectorXd b1(h);
    for (int r = 0; r < h; ++r) {
      for (int i = 0; i < n; ++i) {
        check_finite("hidden_weight", c.hidden_weight(r * n + i), r * n + i);
        w1(r, i) = c.hidden_weight(r * n + i);
      }
      check_finite("hidden_bias", c.hidden_bias(r), r);
      b1(r) = c.hidden_bias(r);
    }
    cl.mlp = TanhMlp(std::move(w1), std::move(b1), std::move(w), c.bias());
  } else {
    cl.neuron = TanhNeuron(std::move(w), c.bias());
  }
  const auto& p = c.provenance();
  m.provenance = {p.experiment_name(), p.sweep_seed(), p.alpha_deg(), p.run_index(), p.selection()};
  if (content_id(c) != m.model_id) {
    throw InputError(fmt::format("{}: model_id {} does not match the checkpoint's content (corrupted or edited)", path,
                                 m.model_id));
  }
  return m;
}

}  // namespace updraft::learning
