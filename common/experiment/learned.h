#pragma once
/// A thermal detector learned from simulated flights with truth, as a detector-training
/// experiment (its learned block, idl/experiment.proto). Its flights come from its sources:
/// scenarios (thermal fields with drift, Dryden gusts, sensor noise), glider types from a
/// standard-class sailplane to the paper's UAV, recorded by an IGC logger at 1 ... 8 s (with
/// or without TAS/VAT) or by an autopilot, read back as a detector reads a real log or live
/// flight states; labels from the truth. Every run of the experiment trains one model (its
/// own initial weights and sample order) on the same training flights, chooses its
/// thresholds on the validation flights by what a pilot following it would lose, and gives
/// the validation's figures as its result; the experiment's model is its best run's. All
/// deterministic from the experiment's seed: a run regenerated anywhere has the same bits.

#include <cstdint>
#include <memory>
#include <vector>

#include "experiment/config.h"
#include "simulation/flight_set.h"
#include "experiment/tuning.h"
#include "learning/detector_model.h"
#include "results.pb.h"

namespace updraft::experiment {

/// A run's result, in order.
enum class LearnedMetric : unsigned {
  kLoss, kAccuracy, kFalseAlarmsPerHour, kMeanDelay_s, kMissedFraction, kRisingInSinkFraction, kRisingOn, kRisingOff,
  kCost_s_per_h, kCount
};
constexpr std::size_t kLearnedMetrics = static_cast<std::size_t>(LearnedMetric::kCount);

/// Samples of the recent past with their truth: the summary inputs and the series per
/// observation (one column each), the true w there.
struct PastSamples {
  Eigen::MatrixXd summary;  ///< kSummaryInputs x n
  Eigen::MatrixXd series;   ///< kSeriesChannels * series length x n
  std::vector<double> w_true_m_s;
  std::size_t size() const { return w_true_m_s.size(); }
};

/// A validation flight: its observations' inputs in time order, with the truth at each.
struct ValidationFlight {
  PastSamples samples;
  std::vector<double> t_s;
};

/// The flights of a detector-training experiment, recorded and turned into inputs: training
/// samples pooled over every flight, validation flights one by one. Built once per process
/// for each set of sources (experiments that differ only in their model share them).
struct LearnedData {
  PastSamples training;
  std::vector<ValidationFlight> validation;
  std::vector<simulation::RecordedFlight> validation_flights;  ///< the same flights as observations, for other methods
  double validation_hours = 0.0;
};
std::shared_ptr<const LearnedData> learned_data(const ExperimentSpec& spec);

/// What a pilot following calls loses, as the experiment's learned block prices it; a false
/// alarm a "rising" start where the true w is below its label's threshold.
CallCosts learned_costs(const ExperimentSpec& spec);

/// Run `run`'s model, trained (its thresholds chosen on the validation flights).
learning::DetectorModel train_learned(const ExperimentSpec& spec, std::uint32_t run);
/// Its validation figures (kLearnedMetrics values, LearnedMetric's order).
std::vector<double> validate_learned(const ExperimentSpec& spec, const learning::DetectorModel& model);
/// Both: what a worker computes for a run of a detector-training experiment.
std::vector<double> learned_run(const ExperimentSpec& spec, std::uint32_t run);

/// The results of a finished detector-training sweep (each run's figures, the chosen run)
/// and the chosen run's model, regenerated.
struct LearnedOutcome {
  results::LearnedResults results;
  learning::DetectorModel model;
  std::uint32_t chosen_run = 0;
};
LearnedOutcome finish_learned(const ExperimentSpec& spec, const std::vector<std::vector<double>>& outputs_by_run);

}  // namespace updraft::experiment
