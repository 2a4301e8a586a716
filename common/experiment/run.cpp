#include "experiment/run.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "experiment/learned.h"
#include "learning/metrics.h"
#include "util/rng.h"

namespace updraft::experiment {

std::uint64_t run_stream_seed(const ExperimentSpec& spec, const RunKey& key, const char* stream) {
  // The angle enters as micro-degrees, so the seed does not depend on the grid's position.
  const auto alpha_key = static_cast<std::uint64_t>(std::llround(spec.alpha_deg.at(key.alpha_index) * 1e6));
  std::uint64_t s = derive_seed(spec.proto.sweep().seed(), alpha_key);
  s = derive_seed(s, key.run_index);
  return derive_seed(s, name_key(stream));
}

std::uint64_t training_stream_seed(const ExperimentSpec& spec, const RunKey& key, const char* stream) {
  if (!spec.proto.training().pooled_alphas()) return run_stream_seed(spec, key, stream);
  std::uint64_t s = derive_seed(spec.proto.sweep().seed(), name_key("pooled alphas"));
  s = derive_seed(s, key.run_index);
  return derive_seed(s, name_key(stream));
}

std::vector<std::uint32_t> training_alphas(const ExperimentSpec& spec, const RunKey& key) {
  const std::size_t n = spec.proto.training().dataset_size();
  if (!spec.proto.training().pooled_alphas()) return std::vector<std::uint32_t>(n, static_cast<std::uint32_t>(key.alpha_index));
  Rng rng(training_stream_seed(spec, key, "pool_alpha"));
  std::vector<std::uint32_t> out(n);
  for (auto& a : out) a = static_cast<std::uint32_t>(rng.below(spec.alpha_deg.size()));
  return out;
}

learning::InputScaling input_scaling(const ExperimentSpec& spec) {
  return static_cast<learning::InputScaling>(spec.proto.network().input_scaling());
}

learning::WeightInit weight_init(const ExperimentSpec& spec) {
  return static_cast<learning::WeightInit>(spec.proto.network().init());
}

std::size_t control_draws(const ExperimentSpec& spec) { return std::max(1u, spec.proto.sweep().control_noise_draws()); }

std::size_t air_samples(const ExperimentSpec& spec, DataSet set) {
  if (spec.learned()) return 0;
  return set == DataSet::kControl ? spec.w_eval_m_s.size() * control_draws(spec) : spec.proto.training().dataset_size();
}

std::vector<double> average_control_draws(const ExperimentSpec& spec, std::vector<double> outputs) {
  const std::size_t n = spec.w_eval_m_s.size(), draws = control_draws(spec);
  if (outputs.size() != n * draws) throw std::invalid_argument("average_control_draws: outputs do not fit the control set");
  if (draws == 1) return outputs;
  std::vector<double> mean(n, 0.0);
  for (std::size_t d = 0; d < draws; ++d)
    for (std::size_t s = 0; s < n; ++s) mean[s] += outputs[d * n + s];
  for (auto& v : mean) v /= static_cast<double>(draws);
  return mean;
}

std::size_t outputs_per_run(const ExperimentSpec& spec) { return spec.learned() ? kLearnedMetrics : spec.w_eval_m_s.size(); }

double output_bound(const ExperimentSpec& spec) { return spec.learned() ? 1e9 : 1.0; }

void generate_air_into(const ExperimentSpec& spec, const RunKey& key, DataSet set, double* w_m_s, double* h_m_s) {
  const std::size_t n = air_samples(spec, set);
  if (n == 0) return;  // a detector-training experiment's runs simulate their own flights
  if (set == DataSet::kControl) {  // the grid, once per noise draw
    for (std::size_t d = 0; d < control_draws(spec); ++d)
      std::copy(spec.w_eval_m_s.begin(), spec.w_eval_m_s.end(), w_m_s + d * spec.w_eval_m_s.size());
  } else {
    const auto& tr = spec.proto.training();
    Rng rng(training_stream_seed(spec, key, "training_air"));
    if (tr.w_distribution() == config::Training::NORMAL) {
      // Truncated to the range by drawing again (the mean lies within it, so this ends).
      for (std::size_t i = 0; i < n; ++i) {
        double& v = w_m_s[i];
        int tries = 0;
        do {
          v = tr.w_mean_m_s() + tr.w_sd_m_s() * rng.normal();
          if (++tries > 1'000'000) throw std::invalid_argument("generate_air: the normal hardly ever falls in the w range");
        } while (v < tr.w_min_m_s() || v > tr.w_max_m_s());
      }
    } else {
      for (std::size_t i = 0; i < n; ++i) w_m_s[i] = rng.uniform(tr.w_min_m_s(), tr.w_max_m_s());
    }
  }
  std::fill(h_m_s, h_m_s + n, spec.proto.air().wind_along_track_m_s());
}

AirSet generate_air(const ExperimentSpec& spec, const RunKey& key, DataSet set) {
  AirSet air;
  air.vertical_m_s.resize(air_samples(spec, set));
  air.horizontal_m_s.resize(air.vertical_m_s.size());
  generate_air_into(spec, key, set, air.vertical_m_s.data(), air.horizontal_m_s.data());
  return air;
}

namespace {

/// The flight through `samples` air samples: emit(state, measurement) for each state, in
/// order (`states_per_sample` per sample). Both forms of fly() are this one loop.
template <class Emit>
void fly_each(const ExperimentSpec& spec, const RunKey& key, DataSet set, const double* w_m_s, const double* h_m_s,
              std::size_t samples, Emit emit) {
  const RunKey stream_key = set == DataSet::kControl ? RunKey{key.alpha_index, 0} : key;
  Rng rng(set == DataSet::kTraining ? training_stream_seed(spec, stream_key, "training_sensors")
                                    : run_stream_seed(spec, stream_key, "control_sensors"));
  const physics::SensorModel sensors(spec.aircraft, spec.noise);
  const double altitude_m = spec.proto.air().altitude_m();
  // The glide through still air is the same for every sample at one alpha; only the air's
  // motion differs (physics::in_air gives the same bits as a full steady_glide). Pooled
  // training samples each have an alpha of their own.
  const std::vector<std::uint32_t> alphas =
      set == DataSet::kTraining && spec.proto.training().pooled_alphas()
          ? training_alphas(spec, key)
          : std::vector<std::uint32_t>(samples, static_cast<std::uint32_t>(key.alpha_index));
  if (alphas.size() != samples) throw std::invalid_argument("fly: the air does not fit the data set");
  std::vector<std::optional<physics::GlideState>> still(spec.alpha_deg.size());
  // Ideal sensors draw nothing: one measurement per sample stands for the whole window.
  const std::size_t per_sample = states_per_sample(spec);
  std::size_t state = 0;
  for (std::size_t i = 0; i < samples; ++i) {
    auto& glide = still[alphas[i]];
    if (!glide) glide = physics::steady_glide(spec.aircraft, spec.alpha_rad(alphas[i]), {}, altitude_m);
    const auto truth = physics::in_air(*glide, {w_m_s[i], h_m_s[i]});
    for (std::size_t k = 0; k < per_sample; ++k) emit(state++, sensors.measure(truth, rng));
  }
}

}  // namespace

std::vector<physics::FlightMeasurement> fly(const ExperimentSpec& spec, const RunKey& key, DataSet set,
                                            const AirSet& air) {
  if (air.horizontal_m_s.size() != air.vertical_m_s.size()) throw std::invalid_argument("fly: w and h differ in length");
  std::vector<physics::FlightMeasurement> out(air.vertical_m_s.size() * states_per_sample(spec));
  fly_each(spec, key, set, air.vertical_m_s.data(), air.horizontal_m_s.data(), air.vertical_m_s.size(),
           [&](std::size_t i, const physics::FlightMeasurement& m) { out[i] = m; });
  return out;
}

void fly_into(const ExperimentSpec& spec, const RunKey& key, DataSet set, const double* w_m_s, const double* h_m_s,
              std::size_t samples, const FlightColumnsOut& out) {
  if (out.states != samples * states_per_sample(spec)) throw std::invalid_argument("fly_into: the columns do not fit the samples");
  fly_each(spec, key, set, w_m_s, h_m_s, samples, [&](std::size_t i, const physics::FlightMeasurement& m) { out.set(i, m); });
}

std::size_t states_per_sample(const ExperimentSpec& spec) {
  const bool ideal = spec.noise.airspeed_m_s == 0.0 && spec.noise.ground_speed_m_s == 0.0 &&
                     spec.noise.vertical_speed_m_s == 0.0 && spec.noise.alpha_rad == 0.0;
  return ideal ? 1 : spec.features.window;
}

std::vector<physics::FlightMeasurement> control_flight(const ExperimentSpec& spec, std::size_t alpha_index) {
  const RunKey key{alpha_index, 0};
  return fly(spec, key, DataSet::kControl, generate_air(spec, key, DataSet::kControl));
}

void input_matrix(const learning::FeatureSpec& spec, const FlightView& flown, Eigen::MatrixXd& x, std::size_t samples) {
  // `window` states per sample, or one standing for all of them.
  const std::size_t per_sample = flown.states == samples * spec.window ? spec.window : 1;
  if (flown.states != samples * per_sample) throw std::invalid_argument("input_matrix: states do not fit the samples");
  const auto n = static_cast<Eigen::Index>(samples);
  const std::size_t f_count = spec.features.size();
  x.resize(static_cast<Eigen::Index>(spec.input_count()), n);
  for (std::size_t f = 0; f < f_count; ++f) {
    const double* column = flown.column[column_of(spec.features[f])];
    const std::size_t stride = flown.stride;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double* window = column + static_cast<std::size_t>(i) * per_sample * stride;
      for (unsigned k = 0; k < spec.window; ++k) {
        x(static_cast<Eigen::Index>(k * f_count + f), i) = window[per_sample == 1 ? 0 : k * stride];
      }
    }
  }
}

Eigen::MatrixXd input_matrix(const learning::FeatureSpec& spec, const FlightView& flown, std::size_t samples) {
  Eigen::MatrixXd x;
  input_matrix(spec, flown, x, samples);
  return x;
}

Eigen::MatrixXd input_matrix(const learning::FeatureSpec& spec, const std::vector<physics::FlightMeasurement>& flown,
                             std::size_t samples) {
  return input_matrix(spec, FlightView::of(flown), samples);
}

std::uint64_t order_seed(const ExperimentSpec& spec) { return derive_seed(spec.proto.sweep().seed(), name_key("order")); }

namespace {

/// A lock-step block of runs: their standardised inputs and targets, their networks, their
/// control sets standardised with each run's own scaling.
struct Block {
  learning::LaneBlock train;
  learning::LaneVector targets;
  learning::LaneNetwork net;
  learning::LaneBlock control;
  std::vector<learning::Standardiser> scaling;  ///< per run (not per padding lane)
  std::vector<Eigen::MatrixXd> raw;             ///< per run: its raw training inputs
};

/// One block per thread, reused from call to call: a block is megabytes, and fresh pages
/// for each would cost more than filling them.
Block& workspace() {
  thread_local Block block;
  return block;
}

/// Fills a block from raw sample-per-column matrices, one per lane, each standardised by
/// its run's scaling; row by row, so that each row of the block is written once. Lanes past
/// `raw.size()` repeat lane 0.
void fill_block(learning::LaneBlock& block, const std::vector<const Eigen::MatrixXd*>& raw,
                const std::vector<learning::Standardiser>& scaling) {
  const std::size_t lanes = block.lanes, inputs = block.inputs, n = raw.size();
  std::vector<double> mean(inputs * n), factor(inputs * n);
  for (std::size_t l = 0; l < n; ++l) {
    for (std::size_t i = 0; i < inputs; ++i) {
      mean[i * n + l] = scaling[l].mean(static_cast<Eigen::Index>(i));
      factor[i * n + l] = scaling[l].factor(static_cast<Eigen::Index>(i));
    }
  }
  for (std::size_t s = 0; s < block.samples; ++s) {
    for (std::size_t i = 0; i < inputs; ++i) {
      double* out = &block.at(s, i, 0);
      for (std::size_t l = 0; l < n; ++l) out[l] = ((*raw[l])(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(s)) - mean[i * n + l]) * factor[i * n + l];
      for (std::size_t l = n; l < lanes; ++l) out[l] = out[0];
    }
  }
}

/// Lanes: a multiple of 8, the widest kernel's vector, whatever kernel runs (padding lanes
/// repeat the first run and are thrown away).
std::size_t padded_lanes(std::size_t runs) { return (runs + 7) / 8 * 8; }

/// A block of the `n` runs from `runs` (read in place, not copied).
Block& build_block(const ExperimentSpec& spec, const RunData* runs, std::size_t n, bool with_control) {
  const auto& fs = spec.features;
  const std::size_t inputs = fs.input_count();
  const std::size_t samples = spec.proto.training().dataset_size();
  const std::size_t lanes = padded_lanes(n);
  Block& b = workspace();
  b.train.reshape(lanes, inputs, samples);
  b.targets.resize(samples * lanes);
  b.net.reshape(lanes, inputs);
  b.scaling.clear();
  if (b.raw.size() < n) b.raw.resize(n);
  auto& raw = b.raw;
  std::vector<const Eigen::MatrixXd*> train_raw, control_raw;
  for (std::size_t l = 0; l < n; ++l) {
    const RunData& r = runs[l];
    if (r.samples != samples || !r.teacher_m_s) throw std::invalid_argument("train_and_evaluate: a run's data set has the wrong size");
    input_matrix(fs, r.flown, raw[l], samples);
    b.scaling.push_back(learning::Standardiser::fit(raw[l], input_scaling(spec)));
    train_raw.push_back(&raw[l]);
    for (std::size_t s = 0; s < samples; ++s) b.targets[s * lanes + l] = learning::target_for(r.teacher_m_s[s]);
    learning::TanhNeuron n(static_cast<Eigen::Index>(inputs));
    Rng weights_rng(training_stream_seed(spec, r.key, "weights"));
    n.randomise(weights_rng, spec.proto.network().init_weight_range(), weight_init(spec));
    for (std::size_t i = 0; i < inputs; ++i) b.net.w[i * lanes + l] = n.weights()(static_cast<Eigen::Index>(i));
    b.net.b[l] = n.bias();
    if (with_control) {
      if (!r.control_inputs || static_cast<std::size_t>(r.control_inputs->rows()) != inputs ||
          static_cast<std::size_t>(r.control_inputs->cols()) != air_samples(spec, DataSet::kControl)) {
        throw std::invalid_argument("train_and_evaluate: a run's control set has the wrong size");
      }
      control_raw.push_back(r.control_inputs);
    }
  }
  fill_block(b.train, train_raw, b.scaling);
  if (with_control) {
    b.control.reshape(lanes, inputs, air_samples(spec, DataSet::kControl));
    fill_block(b.control, control_raw, b.scaling);
  }
  // Padding lanes repeat lane 0 (their results are thrown away).
  for (std::size_t l = n; l < lanes; ++l) {
    for (std::size_t s = 0; s < samples; ++s) b.targets[s * lanes + l] = b.targets[s * lanes];
    for (std::size_t i = 0; i < inputs; ++i) b.net.w[i * lanes + l] = b.net.w[i * lanes];
    b.net.b[l] = b.net.b[0];
  }
  return b;
}

/// The shared sample order, drawn once per experiment shape (every block of a sweep uses it).
const std::vector<std::uint32_t>& shared_order(const ExperimentSpec& spec) {
  struct Cached {
    std::uint64_t seed = 0;
    unsigned epochs = 0;
    std::size_t samples = 0;
    bool shuffled = true;
    std::vector<std::uint32_t> order;
  };
  thread_local Cached cache;
  const auto& tr = spec.proto.training();
  const std::uint64_t seed = order_seed(spec);
  const bool shuffled = tr.sample_order() == config::Training::SHUFFLED;
  if (cache.order.empty() || cache.seed != seed || cache.epochs != tr.epochs() || cache.samples != tr.dataset_size() ||
      cache.shuffled != shuffled) {
    cache = {seed, tr.epochs(), tr.dataset_size(), shuffled, learning::epoch_order(seed, tr.epochs(), tr.dataset_size(), shuffled)};
  }
  return cache.order;
}

void train_block(const ExperimentSpec& spec, Block& b, learning::Isa isa) {
  learning::train_lanes(isa, b.train, b.targets, b.net, shared_order(spec), spec.proto.training().learning_rate());
}

}  // namespace

namespace {

/// A run of the network with a hidden layer: trained alone (the lock-step kernels are for
/// the single neuron), on the same standardised data, targets, initial-weight stream and
/// sample order as a lock-step run.
learning::Classifier train_mlp_run(const ExperimentSpec& spec, const RunData& r) {
  const std::size_t samples = spec.proto.training().dataset_size();
  const RunKey& key = r.key;
  const double* teacher_m_s = r.teacher_m_s;
  const FlightView& flown = r.flown;
  if (r.samples != samples || !teacher_m_s) throw std::invalid_argument("train_and_evaluate: a run's data set has the wrong size");
  learning::Classifier c;
  c.spec = spec.features;
  Eigen::MatrixXd x = input_matrix(spec.features, flown, samples);
  c.scaling = learning::Standardiser::fit(x, input_scaling(spec));
  c.scaling.apply_in_place(x);
  std::vector<double> targets(samples);
  for (std::size_t s = 0; s < samples; ++s) targets[s] = learning::target_for(teacher_m_s[s]);
  learning::TanhMlp mlp(x.rows(), static_cast<Eigen::Index>(spec.proto.network().hidden_units()));
  Rng weights_rng(training_stream_seed(spec, key, "weights"));
  mlp.randomise(weights_rng, spec.proto.network().init_weight_range(), weight_init(spec));
  mlp.train(x, targets, shared_order(spec), spec.proto.training().learning_rate());
  c.mlp = std::move(mlp);
  return c;
}

}  // namespace

learning::Classifier train_run(const ExperimentSpec& spec, const RunKey& key, const std::vector<double>& air_w_m_s,
                               const std::vector<physics::FlightMeasurement>& flown) {
  const RunData run{key, air_w_m_s.data(), air_w_m_s.size(), FlightView::of(flown), nullptr};
  if (spec.proto.network().hidden_units() > 0) return train_mlp_run(spec, run);
  Block& b = build_block(spec, &run, 1, false);
  train_block(spec, b, learning::default_isa());
  learning::Classifier c;
  c.spec = spec.features;
  c.scaling = b.scaling[0];
  Eigen::VectorXd w(static_cast<Eigen::Index>(b.net.inputs));
  for (std::size_t i = 0; i < b.net.inputs; ++i) w(static_cast<Eigen::Index>(i)) = b.net.w[i * b.net.lanes];
  c.neuron = learning::TanhNeuron(std::move(w), b.net.b[0]);
  return c;
}

std::vector<double> evaluate_run(const learning::Classifier& classifier,
                                 const std::vector<physics::FlightMeasurement>& control_flown, std::size_t samples) {
  Eigen::MatrixXd x = input_matrix(classifier.spec, control_flown, samples);
  classifier.scaling.apply_in_place(x);
  std::vector<double> y(static_cast<std::size_t>(x.cols()));
  for (Eigen::Index i = 0; i < x.cols(); ++i) y[static_cast<std::size_t>(i)] = classifier.output_scaled(x.col(i));
  return y;
}

namespace {

bool go_on(const LaneOptions& options) { return !options.go_on || options.go_on(); }

}  // namespace

std::vector<std::vector<double>> train_and_evaluate(const ExperimentSpec& spec, const std::vector<RunData>& runs,
                                                    const LaneOptions& options) {
  std::vector<std::vector<double>> out;
  out.reserve(runs.size());
  if (spec.learned()) {  // each run a detector, trained and judged on the experiment's flights
    for (const auto& r : runs) {
      if (!go_on(options)) return out;
      out.push_back(learned_run(spec, r.key.run_index));
    }
    return out;
  }
  if (spec.proto.network().hidden_units() > 0) {  // run by run
    for (const auto& r : runs) {
      if (!go_on(options)) return out;
      if (!r.control_inputs || static_cast<std::size_t>(r.control_inputs->cols()) != air_samples(spec, DataSet::kControl))
        throw std::invalid_argument("train_and_evaluate: a run's control set has the wrong size");
      const auto c = train_mlp_run(spec, r);
      Eigen::MatrixXd x = *r.control_inputs;
      c.scaling.apply_in_place(x);
      std::vector<double> outputs(static_cast<std::size_t>(x.cols()));
      for (Eigen::Index i = 0; i < x.cols(); ++i) outputs[static_cast<std::size_t>(i)] = c.output_scaled(x.col(i));
      out.push_back(average_control_draws(spec, std::move(outputs)));
    }
    return out;
  }
  const learning::Isa isa = options.isa ? *options.isa : learning::default_isa();
  const std::size_t per_block = std::max(1u, options.lanes);
  learning::LaneVector y;
  for (std::size_t from = 0; from < runs.size(); from += per_block) {
    if (!go_on(options)) return out;
    const std::size_t n = std::min(runs.size() - from, per_block);
    Block& b = build_block(spec, runs.data() + from, n, true);
    train_block(spec, b, isa);
    learning::evaluate_lanes(isa, b.control, b.net, y);
    for (std::size_t l = 0; l < n; ++l) {
      std::vector<double> outputs(b.control.samples);
      for (std::size_t s = 0; s < b.control.samples; ++s) outputs[s] = y[s * b.control.lanes + l];
      out.push_back(average_control_draws(spec, std::move(outputs)));
    }
  }
  return out;
}

learning::Classifier regenerate_classifier(const ExperimentSpec& spec, const RunKey& key) {
  const auto air = generate_air(spec, key, DataSet::kTraining);
  return train_run(spec, key, air.vertical_m_s, fly(spec, key, DataSet::kTraining, air));
}

std::vector<double> execute_run(const ExperimentSpec& spec, const RunKey& key) {
  if (spec.learned()) return learned_run(spec, key.run_index);
  const auto air = generate_air(spec, key, DataSet::kTraining);
  const auto flown = fly(spec, key, DataSet::kTraining, air);
  const auto control = input_matrix(spec.features, control_flight(spec, key.alpha_index), air_samples(spec, DataSet::kControl));
  return train_and_evaluate(spec, {RunData{key, air.vertical_m_s.data(), air.vertical_m_s.size(), FlightView::of(flown), &control}}).front();
}

}  // namespace updraft::experiment
