#include "experiment/run.h"

#include <cmath>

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

std::vector<double> generate_air(const ExperimentSpec& spec, const RunKey& key, DataSet set) {
  if (set == DataSet::kControl) return spec.w_eval_m_s;
  const auto& tr = spec.proto.training();
  Rng rng(run_stream_seed(spec, key, "training_air"));
  std::vector<double> w(tr.dataset_size());
  for (double& v : w) v = rng.uniform(tr.w_min_m_s(), tr.w_max_m_s());
  return w;
}

std::vector<physics::FlightMeasurement> fly(const ExperimentSpec& spec, const RunKey& key, DataSet set,
                                            const std::vector<double>& air_w_m_s) {
  Rng rng(run_stream_seed(spec, key, set == DataSet::kTraining ? "training_sensors" : "control_sensors"));
  const physics::SensorModel sensors(spec.aircraft, spec.noise);
  const double alpha_rad = spec.alpha_rad(key.alpha_index);
  const double altitude_m = spec.proto.air().altitude_m();
  const double wind_m_s = spec.proto.air().wind_along_track_m_s();
  std::vector<physics::FlightMeasurement> out;
  out.reserve(air_w_m_s.size() * spec.features.window);
  for (double w : air_w_m_s) {
    const auto truth = physics::steady_glide(spec.aircraft, alpha_rad, {w, wind_m_s}, altitude_m);
    for (unsigned k = 0; k < spec.features.window; ++k) out.push_back(sensors.measure(truth, rng));
  }
  return out;
}

Eigen::MatrixXd input_matrix(const learning::FeatureSpec& spec, const std::vector<physics::FlightMeasurement>& flown) {
  const auto n = static_cast<Eigen::Index>(flown.size() / spec.window);
  Eigen::MatrixXd x(static_cast<Eigen::Index>(spec.input_count()), n);
  for (Eigen::Index i = 0; i < n; ++i) learning::fill_inputs(spec, &flown[i * spec.window], x.col(i));
  return x;
}

learning::Classifier train_run(const ExperimentSpec& spec, const RunKey& key, const std::vector<double>& air_w_m_s,
                               const std::vector<physics::FlightMeasurement>& flown) {
  learning::Classifier c;
  c.spec = spec.features;
  Eigen::MatrixXd x = input_matrix(spec.features, flown);
  c.scaling = learning::Standardiser::fit(x);
  c.scaling.apply_in_place(x);
  Eigen::VectorXd targets(static_cast<Eigen::Index>(air_w_m_s.size()));
  for (std::size_t i = 0; i < air_w_m_s.size(); ++i) targets(static_cast<Eigen::Index>(i)) = learning::target_for(air_w_m_s[i]);
  c.neuron = learning::TanhNeuron(x.rows());
  Rng weights_rng(run_stream_seed(spec, key, "weights"));
  c.neuron.randomise(weights_rng, spec.proto.network().init_weight_range());
  Rng order_rng(run_stream_seed(spec, key, "order"));
  const auto& tr = spec.proto.training();
  learning::train(c.neuron, x, targets, {tr.epochs(), tr.learning_rate()}, order_rng);
  return c;
}

std::vector<double> evaluate_run(const learning::Classifier& classifier,
                                 const std::vector<physics::FlightMeasurement>& control_flown) {
  Eigen::MatrixXd x = input_matrix(classifier.spec, control_flown);
  classifier.scaling.apply_in_place(x);
  std::vector<double> y(static_cast<std::size_t>(x.cols()));
  for (Eigen::Index i = 0; i < x.cols(); ++i) y[static_cast<std::size_t>(i)] = classifier.neuron.output(x.col(i));
  return y;
}

learning::Classifier regenerate_classifier(const ExperimentSpec& spec, const RunKey& key) {
  const auto air = generate_air(spec, key, DataSet::kTraining);
  return train_run(spec, key, air, fly(spec, key, DataSet::kTraining, air));
}

std::vector<double> execute_run(const ExperimentSpec& spec, const RunKey& key) {
  const auto classifier = regenerate_classifier(spec, key);
  const auto control_air = generate_air(spec, key, DataSet::kControl);
  return evaluate_run(classifier, fly(spec, key, DataSet::kControl, control_air));
}

}  // namespace updraft::experiment
