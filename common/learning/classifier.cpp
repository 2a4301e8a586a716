#include "learning/classifier.h"

#include <fmt/format.h>

#include <algorithm>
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

void detector_to_proto(const DetectorModel& d, model::LearnedDetector* out) {
  out->set_kind(static_cast<model::LearnedDetector::Kind>(d.kind));
  for (Eigen::Index i = 0; i < d.summary_scaling.mean.size(); ++i) {
    out->add_summary_mean(d.summary_scaling.mean(i));
    out->add_summary_scale(d.summary_scaling.scale(i));
  }
  out->set_series_span_s(d.series_span_s);
  out->set_series_step_s(d.series_step_s);
  for (Eigen::Index c = 0; c < d.series_mean.size(); ++c) {
    out->add_series_mean(d.series_mean(c));
    out->add_series_scale(d.series_scale(c));
  }
  switch (d.kind) {
    case DetectorKind::kNeuron:
      for (Eigen::Index i = 0; i < d.neuron.weights().size(); ++i) out->add_weight(d.neuron.weights()(i));
      out->set_bias(d.neuron.bias());
      break;
    case DetectorKind::kMlp: {
      const auto& mlp = *d.mlp;
      out->set_hidden_units(static_cast<std::uint32_t>(mlp.hidden()));
      for (Eigen::Index r = 0; r < mlp.hidden(); ++r)
        for (Eigen::Index i = 0; i < mlp.inputs(); ++i) out->add_hidden_weight(mlp.hidden_weights()(r, i));
      for (Eigen::Index r = 0; r < mlp.hidden(); ++r) out->add_hidden_bias(mlp.hidden_bias()(r));
      for (Eigen::Index r = 0; r < mlp.hidden(); ++r) out->add_weight(mlp.output_weights()(r));
      out->set_bias(mlp.output_bias());
      break;
    }
    case DetectorKind::kConv:
      out->set_conv_filters(static_cast<std::uint32_t>(d.conv->filters()));
      out->set_conv_kernel(static_cast<std::uint32_t>(d.conv->kernel()));
      out->set_conv_pools(static_cast<std::uint32_t>(d.conv->pools()));
      for (double v : d.conv->parameters()) out->add_conv_parameter(v);
      break;
  }
  out->set_rising_on(d.rising_on);
  out->set_rising_off(d.rising_off);
  out->set_sinking_below(d.sinking_below);
  out->set_label_w_m_s(d.label_w_m_s);
}

model::Checkpoint to_proto(const Model& m) {
  model::Checkpoint c;
  if (m.detector) {
    c.set_format_version(kCheckpointFormatVersionDetector);
    c.set_model_id(m.model_id);
    detector_to_proto(*m.detector, c.mutable_learned());
    auto* p = c.mutable_provenance();
    p->set_experiment_name(m.provenance.experiment_name);
    p->set_sweep_seed(m.provenance.sweep_seed);
    p->set_run_index(m.provenance.run_index);
    p->set_software_version(UPDRAFT_VERSION);
    p->set_selection(m.provenance.selection);
    return c;
  }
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

namespace {

DetectorModel detector_of(const model::LearnedDetector& l, const std::string& path) {
  auto fail = [&](const std::string& why) -> DetectorModel { throw InputError(fmt::format("{}: learned.{}", path, why)); };
  auto finite = [&](const char* name, double v, int i) {
    if (!std::isfinite(v)) fail(fmt::format("{}[{}] is not finite", name, i));
  };
  DetectorModel d;
  if (l.kind() < model::LearnedDetector::NEURON || l.kind() > model::LearnedDetector::CONV)
    fail(fmt::format("kind: {} is not NEURON, MLP or CONV", static_cast<int>(l.kind())));
  d.kind = static_cast<DetectorKind>(l.kind());
  const int s = l.summary_mean_size();
  if (s < 1 || s > 1024 || l.summary_scale_size() != s)
    fail(fmt::format("summary_mean and summary_scale: {} and {} values; one per summary input (1 ... 1024)", s,
                     l.summary_scale_size()));
  d.summary_scaling.mean.resize(s);
  d.summary_scaling.scale.resize(s);
  for (int i = 0; i < s; ++i) {
    finite("summary_mean", l.summary_mean(i), i);
    finite("summary_scale", l.summary_scale(i), i);
    if (!(l.summary_scale(i) > 0.0)) fail(fmt::format("summary_scale[{}] must be > 0", i));
    d.summary_scaling.mean(i) = l.summary_mean(i);
    d.summary_scaling.scale(i) = l.summary_scale(i);
  }
  if (!(l.series_step_s() >= 0.01) || !(l.series_span_s() >= l.series_step_s()) || l.series_span_s() > 600.0 ||
      !(l.series_span_s() / l.series_step_s() <= 4096.0))
    fail(fmt::format("series_span_s {} and series_step_s {}: a step of 0.01 s or more and a span of one step to 600 s, "
                     "at most 4096 steps",
                     l.series_span_s(), l.series_step_s()));
  d.series_span_s = l.series_span_s();
  d.series_step_s = l.series_step_s();
  if (l.series_mean_size() != 2 || l.series_scale_size() != 2) fail("series_mean and series_scale: one per channel (2)");
  d.series_mean.resize(2);
  d.series_scale.resize(2);
  for (int c = 0; c < 2; ++c) {
    finite("series_mean", l.series_mean(c), c);
    if (!(l.series_scale(c) > 0.0) || !std::isfinite(l.series_scale(c))) fail(fmt::format("series_scale[{}] must be > 0", c));
    d.series_mean(c) = l.series_mean(c);
    d.series_scale(c) = l.series_scale(c);
  }
  for (int i = 0; i < l.weight_size(); ++i) finite("weight", l.weight(i), i);
  finite("bias", l.bias(), 0);
  switch (d.kind) {
    case DetectorKind::kNeuron: {
      if (l.weight_size() != s) fail(fmt::format("weight: {} values, the neuron needs {}", l.weight_size(), s));
      d.neuron = TanhNeuron(Eigen::Map<const Eigen::VectorXd>(l.weight().data(), s), l.bias());
      break;
    }
    case DetectorKind::kMlp: {
      const int h = static_cast<int>(l.hidden_units());
      if (h < 1 || h > 4096) fail(fmt::format("hidden_units: {}, allowed 1 ... 4096", h));
      if (l.hidden_weight_size() != h * s || l.hidden_bias_size() != h || l.weight_size() != h)
        fail(fmt::format("hidden_weight, hidden_bias, weight: {}, {}, {} values; the network needs {}, {}, {}",
                         l.hidden_weight_size(), l.hidden_bias_size(), l.weight_size(), h * s, h, h));
      Eigen::MatrixXd w1(h, s);
      Eigen::VectorXd b1(h), w2(h);
      for (int r = 0; r < h; ++r) {
        for (int i = 0; i < s; ++i) {
          finite("hidden_weight", l.hidden_weight(r * s + i), r * s + i);
          w1(r, i) = l.hidden_weight(r * s + i);
        }
        finite("hidden_bias", l.hidden_bias(r), r);
        b1(r) = l.hidden_bias(r);
        w2(r) = l.weight(r);
      }
      d.mlp = TanhMlp(std::move(w1), std::move(b1), std::move(w2), l.bias());
      break;
    }
    case DetectorKind::kConv: {
      const std::size_t n = d.series_length();
      if (l.conv_filters() < 1 || l.conv_filters() > 256 || l.conv_kernel() < 1 || l.conv_kernel() > n ||
          l.conv_pools() < 1 || l.conv_pools() > n - l.conv_kernel() + 1)
        fail(fmt::format("conv_filters {}, conv_kernel {}, conv_pools {}: 1 ... 256 filters, a kernel within the "
                         "series of {} and segments within its positions",
                         l.conv_filters(), l.conv_kernel(), l.conv_pools(), n));
      TanhConv conv(2, n, l.conv_filters(), l.conv_kernel(), l.conv_pools(), static_cast<std::size_t>(s));
      if (static_cast<std::size_t>(l.conv_parameter_size()) != conv.parameter_count())
        fail(fmt::format("conv_parameter: {} values, the network needs {}", l.conv_parameter_size(), conv.parameter_count()));
      for (int i = 0; i < l.conv_parameter_size(); ++i) finite("conv_parameter", l.conv_parameter(i), i);
      conv.set_parameters({l.conv_parameter().begin(), l.conv_parameter().end()});
      d.conv = std::move(conv);
      break;
    }
  }
  for (auto [name, v] : {std::pair{"rising_on", l.rising_on()}, std::pair{"rising_off", l.rising_off()},
                         std::pair{"sinking_below", l.sinking_below()}})
    if (!(v > -1.0 && v < 1.0)) fail(fmt::format("{}: {} is outside (-1, 1), where the output lies", name, v));
  if (!(l.rising_off() <= l.rising_on())) fail(fmt::format("rising_off {} must not exceed rising_on {}", l.rising_off(), l.rising_on()));
  d.rising_on = l.rising_on();
  d.rising_off = l.rising_off();
  d.sinking_below = l.sinking_below();
  if (!std::isfinite(l.label_w_m_s())) fail("label_w_m_s is not finite");
  d.label_w_m_s = l.label_w_m_s();
  return d;
}

}  // namespace

Model parse_checkpoint(const std::string& bytes, const std::string& path) {
  model::Checkpoint c;
  if (!c.ParseFromString(bytes)) throw InputError(fmt::format("{}: not a model checkpoint (Protobuf parse failed)", path));
  if (c.format_version() == kCheckpointFormatVersionDetector) {
    if (!c.has_learned()) throw InputError(fmt::format("{}: format_version 3 without its learned detector", path));
    Model m;
    m.model_id = c.model_id();
    m.detector = detector_of(c.learned(), path);
    const auto& p = c.provenance();
    m.provenance = {p.experiment_name(), p.sweep_seed(), p.alpha_deg(), p.run_index(), p.selection()};
    if (content_id(c) != m.model_id)
      throw InputError(fmt::format("{}: model_id {} does not match the checkpoint's content (corrupted or edited)", path,
                                   m.model_id));
    return m;
  }
  if (c.format_version() != kCheckpointFormatVersion && c.format_version() != kCheckpointFormatVersionMlp) {
    throw InputError(fmt::format("{}: format_version {} is not supported (this build reads {}, {} and {})", path,
                                 c.format_version(), kCheckpointFormatVersion, kCheckpointFormatVersionMlp,
                                 kCheckpointFormatVersionDetector));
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
    const auto& have = m.classifier.spec.features;
    if (std::find(have.begin(), have.end(), static_cast<Feature>(f)) != have.end())
      throw InputError(fmt::format("{}: field feature: value {} is listed twice", path, f));
    m.classifier.spec.features.push_back(static_cast<Feature>(f));
  }
  // Bounded as an experiment's window is, so that the network's sizes fit an int.
  if (c.window() < 1 || c.window() > kMaxWindow)
    throw InputError(fmt::format("{}: field window {} is outside 1 ... {}", path, c.window(), kMaxWindow));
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
