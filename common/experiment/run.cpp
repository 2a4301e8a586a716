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

std::size_t air_samples(const ExperimentSpec& spec, DataSet set) {
  return set == DataSet::kControl ? spec.w_eval_m_s.size() : spec.proto.training().dataset_size();
}

AirSet generate_air(const ExperimentSpec& spec, const RunKey& key, DataSet set) {
  AirSet air;
  if (set == DataSet::kControl) {
    air.vertical_m_s = spec.w_eval_m_s;
  } else {
    const auto& tr = spec.proto.training();
    Rng rng(run_stream_seed(spec, key, "training_air"));
    air.vertical_m_s.resize(tr.dataset_size());
    for (double& v : air.vertical_m_s) v = rng.uniform(tr.w_min_m_s(), tr.w_max_m_s());
  }
  air.horizontal_m_s.assign(air.vertical_m_s.size(), spec.proto.air().wind_along_track_m_s());
  return air;
}

std::vector<physics::FlightMeasurement> fly(const ExperimentSpec& spec, const RunKey& key, DataSet set,
                                            const AirSet& air) {
  const RunKey stream_key = set == DataSet::kControl ? RunKey{key.alpha_index, 0} : key;
  Rng rng(run_stream_seed(spec, stream_key, set == DataSet::kTraining ? "training_sensors" : "control_sensors"));
  const physics::SensorModel sensors(spec.aircraft, spec.noise);
  const double alpha_rad = spec.alpha_rad(key.alpha_index);
  const double altitude_m = spec.proto.air().altitude_m();
  std::vector<physics::FlightMeasurement> out;
  out.reserve(air.vertical_m_s.size() * spec.features.window);
  for (std::size_t i = 0; i < air.vertical_m_s.size(); ++i) {
    const auto truth =
        physics::steady_glide(spec.aircraft, alpha_rad, {air.vertical_m_s[i], air.horizontal_m_s[i]}, altitude_m);
    for (unsigned k = 0; k < spec.features.window; ++k) out.push_back(sensors.measure(truth, rng));
  }
  return out;
}

std::vector<physics::FlightMeasurement> control_flight(const ExperimentSpec& spec, std::size_t alpha_index) {
  const RunKey key{alpha_index, 0};
  return fly(spec, key, DataSet::kControl, generate_air(spec, key, DataSet::kControl));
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

std::vector<std::vector<double>> train_and_evaluate(const ExperimentSpec& spec, const std::vector<RunData>& runs) {
  std::vector<std::vector<double>> out;
  out.reserve(runs.size());
  for (const RunData& r : runs) out.push_back(evaluate_run(train_run(spec, r.key, *r.teacher_m_s, *r.flown), *r.control));
  return out;
}

learning::Classifier regenerate_classifier(const ExperimentSpec& spec, const RunKey& key) {
  const auto air = generate_air(spec, key, DataSet::kTraining);
  return train_run(spec, key, air.vertical_m_s, fly(spec, key, DataSet::kTraining, air));
}

std::vector<double> execute_run(const ExperimentSpec& spec, const RunKey& key) {
  return evaluate_run(regenerate_classifier(spec, key), control_flight(spec, key.alpha_index));
}

}  // namespace updraft::experiment
