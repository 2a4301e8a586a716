#include "experiment/learned.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <numeric>

#include "detection/kinematics.h"
#include "detection/learned_inputs.h"
#include "simulation/live.h"
#include "simulation/scoring.h"
#include "simulation/simulate.h"
#include "simulation/simulated_log.h"
#include "flightlog/reading.h"
#include "learning/lockstep.h"
#include "simulation/flight_set.h"
#include "experiment/tuning.h"
#include "learning/metrics.h"
#include "util/error.h"
#include "util/rng.h"

namespace updraft::experiment {

namespace {

using detection::kSeriesChannels;
using detection::kSummaryInputs;

std::size_t series_length(const config::LearnedTraining& l) {
  return static_cast<std::size_t>(std::lround(l.series_span_s()));  // at 1 s steps
}

/// The inputs at every observation of a recorded flight (from 4 s of past on, as the
/// detector calls), appended to `out`; the times to `t_s` if given.
void append_inputs(const simulation::RecordedFlight& r, std::size_t length, PastSamples& out, std::vector<double>* t_s) {
  detection::Kinematics k(r.polar);
  detection::InputHistory h;
  std::vector<std::array<double, kSummaryInputs>> summaries;
  std::vector<std::vector<double>> series;
  std::vector<double> w;
  Eigen::VectorXd s(static_cast<Eigen::Index>(kSummaryInputs));
  Eigen::VectorXd x(static_cast<Eigen::Index>(kSeriesChannels * length));
  for (std::size_t i = 0; i < r.observations.size(); ++i) {
    const auto& o = r.observations[i];
    const auto m = k.update(o);
    if (!m) {
      h.clear();
      continue;
    }
    h.add(*m, o.m.airspeed_m_s, o.z_m);
    if (h.span_s() < 4.0) continue;
    h.summary(s);
    h.series(x, static_cast<double>(length), 1.0);
    std::array<double, kSummaryInputs> a{};
    for (std::size_t j = 0; j < kSummaryInputs; ++j) a[j] = s(static_cast<Eigen::Index>(j));
    summaries.push_back(a);
    series.emplace_back(x.data(), x.data() + x.size());
    w.push_back(r.w_true_m_s[i]);
    if (t_s) t_s->push_back(o.t_s);
  }
  const auto from = static_cast<Eigen::Index>(out.size());
  const auto n = static_cast<Eigen::Index>(w.size());
  out.summary.conservativeResize(static_cast<Eigen::Index>(kSummaryInputs), from + n);
  out.series.conservativeResize(static_cast<Eigen::Index>(kSeriesChannels * length), from + n);
  for (Eigen::Index j = 0; j < n; ++j) {
    for (std::size_t q = 0; q < kSummaryInputs; ++q) out.summary(static_cast<Eigen::Index>(q), from + j) = summaries[static_cast<std::size_t>(j)][q];
    for (std::size_t q = 0; q < kSeriesChannels * length; ++q)
      out.series(static_cast<Eigen::Index>(q), from + j) = series[static_cast<std::size_t>(j)][q];
  }
  out.w_true_m_s.insert(out.w_true_m_s.end(), w.begin(), w.end());
}

std::shared_ptr<const LearnedData> build_data(const ExperimentSpec& spec) {
  const auto& l = spec.proto.learned();
  auto data = std::make_shared<LearnedData>();
  const std::size_t length = series_length(l);
  const std::uint64_t base = derive_seed(spec.proto.sweep().seed(), name_key("learned flights"));
  for (int si = 0; si < l.source_size(); ++si) {
    const auto& src = l.source(si);
    const auto scenario = load_experiment(spec.learned_scenarios.at(static_cast<std::size_t>(si)));
    const std::uint64_t source_seed = derive_seed(base, static_cast<std::uint64_t>(si));
    for (const auto& r : simulation::record_flights(scenario, src, src.flights(), source_seed, l.polar_error()))
      append_inputs(r, length, data->training, nullptr);
    for (auto& r : simulation::record_flights(scenario, src, src.validation_flights(), derive_seed(source_seed, name_key("validation")),
                                  l.polar_error())) {
      ValidationFlight v;
      append_inputs(r, length, v.samples, &v.t_s);
      if (v.t_s.size() > 1) data->validation_hours += (v.t_s.back() - v.t_s.front()) / 3600.0;
      data->validation.push_back(std::move(v));
      data->validation_flights.push_back(std::move(r));
    }
  }
  if (data->training.size() == 0) throw InputError(fmt::format("{}: learned: the sources gave no training samples", spec.source));
  return data;
}

/// What the flights depend on: the sources, the polar error, the series, the seed (and the
/// scenarios, whose files go into the sweep id).
std::string data_key(const ExperimentSpec& spec) {
  config::LearnedTraining l;
  *l.mutable_source() = spec.proto.learned().source();
  l.set_polar_error(spec.proto.learned().polar_error());
  l.set_series_span_s(spec.proto.learned().series_span_s());
  std::string key = l.SerializeAsString() + fmt::format("/{}", spec.proto.sweep().seed());
  for (const auto& s : spec.learned_scenarios) key += "/" + s;
  return key;
}

double target_of(double w_m_s, double label_w_m_s) { return w_m_s >= label_w_m_s ? 1.0 : -1.0; }

/// The scale of an input a model does not use: any value of it standardises to 0.
constexpr double kUnused = 1e300;

}  // namespace

CallCosts learned_costs(const ExperimentSpec& spec) {
  const auto& l = spec.proto.learned();
  CallCosts c;
  c.false_alarm_s = l.false_alarm_cost_s();
  c.delay = l.delay_cost();
  c.miss_s = l.miss_cost_s();
  c.sink = l.sink_cost();
  c.scoring.core_threshold_m_s = 1.0;
  c.scoring.false_alarm_below_m_s = l.label_w_m_s();
  return c;
}

std::shared_ptr<const LearnedData> learned_data(const ExperimentSpec& spec) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const LearnedData>> cache;
  const std::string key = data_key(spec);
  std::lock_guard lock(mutex);
  auto it = cache.find(key);
  if (it == cache.end()) {
    if (cache.size() >= 4) cache.clear();  // a study's variants come data set after data set
    it = cache.emplace(key, build_data(spec)).first;
  }
  return it->second;
}

namespace {

/// The training set of a run's experiment: every rising sample up to the balance, and as
/// many of the others as the balance asks, at most max_samples, chosen by a seeded shuffle.
std::vector<std::size_t> balanced_indices(const ExperimentSpec& spec, const PastSamples& all) {
  const auto& l = spec.proto.learned();
  std::vector<std::size_t> rising, other;
  for (std::size_t i = 0; i < all.size(); ++i) (all.w_true_m_s[i] >= l.label_w_m_s() ? rising : other).push_back(i);
  Rng rng(derive_seed(spec.proto.sweep().seed(), name_key("balance")));
  auto shuffle = [&](std::vector<std::size_t>& v) {
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.below(i)]);
  };
  shuffle(rising);
  shuffle(other);
  const double rf = l.rising_fraction();
  const auto cap = static_cast<std::size_t>(l.max_samples());
  std::size_t n_rising = std::min<std::size_t>(rising.size(), static_cast<std::size_t>(rf * static_cast<double>(cap)));
  std::size_t n_other = std::min<std::size_t>(other.size(), static_cast<std::size_t>(static_cast<double>(n_rising) * (1 - rf) / rf));
  if (n_rising + n_other < cap && n_other == other.size())  // few others: take more rising samples
    n_rising = std::min(rising.size(), cap - n_other);
  std::vector<std::size_t> out(rising.begin(), rising.begin() + static_cast<long>(n_rising));
  out.insert(out.end(), other.begin(), other.begin() + static_cast<long>(n_other));
  std::sort(out.begin(), out.end());
  return out;
}

/// Per channel of the series: the mean and standard deviation of all its values.
void fit_series(const Eigen::MatrixXd& series, std::size_t length, Eigen::VectorXd& mean, Eigen::VectorXd& scale) {
  mean.resize(static_cast<Eigen::Index>(kSeriesChannels));
  scale.resize(static_cast<Eigen::Index>(kSeriesChannels));
  for (std::size_t c = 0; c < kSeriesChannels; ++c) {
    const auto block = series.middleRows(static_cast<Eigen::Index>(c * length), static_cast<Eigen::Index>(length));
    const double m = block.mean();
    const double var = (block.array() - m).square().mean();
    mean(static_cast<Eigen::Index>(c)) = m;
    scale(static_cast<Eigen::Index>(c)) = var > 1e-24 ? std::sqrt(var) : 1.0;
  }
}

/// Each validation observation's output, flight by flight.
std::vector<std::vector<double>> validation_outputs(const learning::DetectorModel& model, const LearnedData& data) {
  std::vector<std::vector<double>> out;
  for (const auto& f : data.validation) {
    std::vector<double> y(f.samples.size());
    for (std::size_t i = 0; i < y.size(); ++i)
      y[i] = model.output(f.samples.summary.col(static_cast<Eigen::Index>(i)), f.samples.series.col(static_cast<Eigen::Index>(i)));
    out.push_back(std::move(y));
  }
  return out;
}

/// Each validation flight's outputs as scores to threshold.
std::vector<FlightScores> validation_scores(const LearnedData& data, const std::vector<std::vector<double>>& outputs) {
  std::vector<FlightScores> out;
  for (std::size_t f = 0; f < data.validation.size(); ++f)
    out.push_back({data.validation[f].t_s, data.validation[f].samples.w_true_m_s, outputs[f]});
  return out;
}

/// The calls with thresholds (on, off) and hysteresis over every validation flight, scored
/// against its truth.
Judged judge(const ExperimentSpec& spec, const LearnedData& data, const std::vector<std::vector<double>>& outputs, double on,
             double off) {
  return judge_calls(hysteresis_calls(validation_scores(data, outputs), on, off, OffRule::kBelow), learned_costs(spec));
}

/// The thresholds with the least cost on the validation flights: the search every method
/// gets (experiment/tuning.h).
void choose_thresholds(const ExperimentSpec& spec, const LearnedData& data, learning::DetectorModel& model) {
  auto search = kOutputSearch;
  search.confirm = false;  // a checkpoint carries no confirmation time
  const auto t = best_thresholds(validation_scores(data, validation_outputs(model, data)), search, learned_costs(spec));
  model.rising_on = t.on;
  model.rising_off = t.off;
}

}  // namespace

learning::DetectorModel train_learned(const ExperimentSpec& spec, std::uint32_t run) {
  const auto& l = spec.proto.learned();
  const auto data = learned_data(spec);
  const std::size_t length = series_length(l);
  const auto picked = balanced_indices(spec, data->training);
  const auto n = static_cast<Eigen::Index>(picked.size());
  Eigen::MatrixXd summary(static_cast<Eigen::Index>(kSummaryInputs), n);
  Eigen::MatrixXd series(static_cast<Eigen::Index>(kSeriesChannels * length), l.model() == config::LearnedTraining::CONV ? n : 0);
  std::vector<double> targets(picked.size());
  for (Eigen::Index j = 0; j < n; ++j) {
    const auto i = static_cast<Eigen::Index>(picked[static_cast<std::size_t>(j)]);
    summary.col(j) = data->training.summary.col(i);
    if (series.cols() > 0) series.col(j) = data->training.series.col(i);
    targets[static_cast<std::size_t>(j)] = target_of(data->training.w_true_m_s[static_cast<std::size_t>(i)], l.label_w_m_s());
  }
  learning::DetectorModel m;
  m.kind = static_cast<learning::DetectorKind>(l.model());
  m.label_w_m_s = l.label_w_m_s();
  m.series_span_s = static_cast<double>(length);
  m.series_step_s = 1.0;
  m.sinking_below = -0.5;
  m.summary_scaling = learning::Standardiser::fit(summary);
  if (series.cols() > 0) {
    fit_series(series, length, m.series_mean, m.series_scale);
  } else {
    m.series_mean = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(kSeriesChannels));
    m.series_scale = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(kSeriesChannels));
  }
  if (!l.turn_inputs()) {
    // Without the turn rate: its inputs scale to 0 whatever they are (an infinite scale, kept
    // in the checkpoint), in training and whenever the model calls.
    for (const auto in : {detection::SummaryInput::kTurn8s, detection::SummaryInput::kTurn30s}) {
      m.summary_scaling.mean(static_cast<Eigen::Index>(in)) = 0.0;
      m.summary_scaling.scale(static_cast<Eigen::Index>(in)) = kUnused;
    }
    m.series_mean(1) = 0.0;  // the |turn rate| channel
    m.series_scale(1) = kUnused;
  }
  m.summary_scaling.apply_in_place(summary);
  if (series.cols() > 0)
    for (Eigen::Index j = 0; j < n; ++j) m.scale_series(series.col(j));
  const auto inputs = static_cast<Eigen::Index>(kSummaryInputs);
  Rng weights(derive_seed(derive_seed(spec.proto.sweep().seed(), run), name_key("learned weights")));
  const auto order = learning::epoch_order(derive_seed(derive_seed(spec.proto.sweep().seed(), run), name_key("learned order")),
                                           l.epochs(), picked.size());
  const double eta = l.learning_rate();
  switch (m.kind) {
    case learning::DetectorKind::kNeuron: {
      Eigen::VectorXd w(inputs);
      for (Eigen::Index i = 0; i < inputs; ++i) w(i) = learning::initial_weight(weights, learning::WeightInit::kUniformRange, 0.1, inputs, 1);
      double b = 0.0;
      for (const auto s : order) {
        const auto x = summary.col(static_cast<Eigen::Index>(s));
        const double y = std::tanh(b + w.dot(x));
        const double delta = (targets[s] - y) * (1.0 - y * y);
        w += eta * delta * x;
        b += eta * delta;
      }
      m.neuron = learning::TanhNeuron(std::move(w), b);
      break;
    }
    case learning::DetectorKind::kMlp: {
      learning::TanhMlp mlp(inputs, static_cast<Eigen::Index>(l.hidden_units()));
      mlp.randomise(weights, 0.0, learning::WeightInit::kGlorotUniform);
      for (const auto s : order) mlp.train_sample(summary.col(static_cast<Eigen::Index>(s)), targets[s], eta);
      m.mlp = std::move(mlp);
      break;
    }
    case learning::DetectorKind::kConv: {
      const auto kernel = static_cast<std::size_t>(std::max(1L, std::lround(l.conv_kernel_s())));
      learning::TanhConv conv(kSeriesChannels, length, l.conv_filters(), std::min(kernel, length),
                              std::min<std::size_t>(l.conv_pools(), length - std::min(kernel, length) + 1), kSummaryInputs);
      conv.randomise(weights, 0.0, learning::WeightInit::kGlorotUniform);
      for (const auto s : order)
        conv.train_sample(series.col(static_cast<Eigen::Index>(s)), summary.col(static_cast<Eigen::Index>(s)), targets[s], eta);
      m.conv = std::move(conv);
      break;
    }
  }
  choose_thresholds(spec, *data, m);
  return m;
}

std::vector<double> validate_learned(const ExperimentSpec& spec, const learning::DetectorModel& model) {
  const auto data = learned_data(spec);
  const auto outputs = validation_outputs(model, *data);
  double loss = 0.0;
  std::size_t right = 0, n = 0;
  for (std::size_t f = 0; f < data->validation.size(); ++f)
    for (std::size_t i = 0; i < outputs[f].size(); ++i) {
      const double t = target_of(data->validation[f].samples.w_true_m_s[i], model.label_w_m_s);
      loss += 0.5 * (t - outputs[f][i]) * (t - outputs[f][i]);
      right += (outputs[f][i] > 0) == (t > 0);
      ++n;
    }
  const auto j = judge(spec, *data, outputs, model.rising_on, model.rising_off);
  std::vector<double> out(kLearnedMetrics);
  out[static_cast<std::size_t>(LearnedMetric::kLoss)] = n ? loss / static_cast<double>(n) : 0.0;
  out[static_cast<std::size_t>(LearnedMetric::kAccuracy)] = n ? static_cast<double>(right) / static_cast<double>(n) : 0.0;
  out[static_cast<std::size_t>(LearnedMetric::kFalseAlarmsPerHour)] = j.false_alarms_per_hour;
  out[static_cast<std::size_t>(LearnedMetric::kMeanDelay_s)] = j.mean_delay_s;
  out[static_cast<std::size_t>(LearnedMetric::kMissedFraction)] = j.missed_fraction;
  out[static_cast<std::size_t>(LearnedMetric::kRisingInSinkFraction)] = j.rising_in_sink;
  out[static_cast<std::size_t>(LearnedMetric::kRisingOn)] = model.rising_on;
  out[static_cast<std::size_t>(LearnedMetric::kRisingOff)] = model.rising_off;
  out[static_cast<std::size_t>(LearnedMetric::kCost_s_per_h)] = j.cost;
  return out;
}

std::vector<double> learned_run(const ExperimentSpec& spec, std::uint32_t run) {
  return validate_learned(spec, train_learned(spec, run));
}

LearnedOutcome finish_learned(const ExperimentSpec& spec, const std::vector<std::vector<double>>& outputs_by_run) {
  LearnedOutcome out;
  const auto cost = static_cast<std::size_t>(LearnedMetric::kCost_s_per_h);
  for (std::uint32_t r = 0; r < outputs_by_run.size(); ++r) {
    const auto& y = outputs_by_run[r];
    if (y.size() != kLearnedMetrics) throw std::invalid_argument("finish_learned: a run's result has the wrong size");
    auto* run = out.results.add_run();
    run->set_run_index(r);
    run->set_loss(y[0]);
    run->set_accuracy(y[1]);
    run->set_false_alarms_per_hour(y[2]);
    run->set_mean_delay_s(y[3]);
    run->set_missed_fraction(y[4]);
    run->set_rising_in_sink_fraction(y[5]);
    run->set_rising_on(y[6]);
    run->set_rising_off(y[7]);
    run->set_cost_s_per_hour(y[8]);
    if (y[cost] < outputs_by_run[out.chosen_run][cost]) out.chosen_run = r;
  }
  out.results.set_chosen_run(out.chosen_run);
  const auto data = learned_data(spec);
  out.results.set_training_samples(balanced_indices(spec, data->training).size());
  std::size_t validation_samples = 0;
  for (const auto& v : data->validation) validation_samples += v.samples.size();
  out.results.set_validation_samples(validation_samples);
  out.results.set_validation_hours(data->validation_hours);
  out.model = train_learned(spec, out.chosen_run);
  const auto judged = judge(spec, *data, validation_outputs(out.model, *data), out.model.rising_on, out.model.rising_off);
  out.results.set_validation_encounters(static_cast<std::uint32_t>(judged.encounters));
  return out;
}

}  // namespace updraft::experiment
