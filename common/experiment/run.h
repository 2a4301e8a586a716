#pragma once
/// One repeated run of the paper's experiment at one angle of attack: fresh random
/// weights, a fresh random training set, full training, evaluation on the control set.
/// Every random number derives from (sweep seed, alpha, run index) alone, so any run can be
/// regenerated anywhere; the steps are split the way the distributed processes split them
/// (air truth -> flight states -> training), and the in-process sweep calls the same code.

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "experiment/config.h"
#include "experiment/flight_columns.h"
#include "experiment/run_key.h"
#include "learning/classifier.h"
#include "learning/lockstep.h"
#include "physics/sensors.h"

namespace updraft::experiment {

enum class DataSet : std::uint8_t { kTraining = 0, kControl = 1 };

/// The random streams of one run; each names its use so the streams never overlap.
std::uint64_t run_stream_seed(const ExperimentSpec& spec, const RunKey& key, const char* stream);

/// The seed of a training stream ("training_air", "training_sensors", "weights",
/// "pool_alpha"): run_stream_seed's, or, with pooled alphas, one of the run index alone, so
/// that every alpha's run r trains the same network on the same samples.
std::uint64_t training_stream_seed(const ExperimentSpec& spec, const RunKey& key, const char* stream);

/// The alpha (index into the grid) each training sample of a run is flown at: the run's
/// own, or, with pooled alphas, drawn at random per sample from the whole grid.
std::vector<std::uint32_t> training_alphas(const ExperimentSpec& spec, const RunKey& key);

/// The air's truth for a data set, one entry per sample.
struct AirSet {
  std::vector<double> vertical_m_s;    ///< w, positive up
  std::vector<double> horizontal_m_s;  ///< wind along track, positive = tail wind
};

/// Expected number of air samples in a data set (none for a detector-training experiment,
/// whose runs simulate their own flights, experiment/learned.h).
std::size_t air_samples(const ExperimentSpec& spec, DataSet set);
/// How many noisy draws of the control inputs a run's output at each control w averages
/// (sweep.control_noise_draws; the control set holds the grid once per draw).
std::size_t control_draws(const ExperimentSpec& spec);
/// A run's outputs on the whole control set, averaged over the draws: one per control w.
std::vector<double> average_control_draws(const ExperimentSpec& spec, std::vector<double> outputs);

/// The values of one run's result: its outputs over the control grid, or (a detector-
/// training experiment) its validation figures.
std::size_t outputs_per_run(const ExperimentSpec& spec);
/// The largest magnitude a result's value may have: 1 for a tanh output; a detector-training
/// run's figures (false alarms per hour, seconds) are finite and below 1e9.
double output_bound(const ExperimentSpec& spec);

/// The air's truth for a data set: training, w uniform in the training range (a fresh set
/// per run); control, the evaluation grid (the same for every run of an alpha). The wind
/// is the experiment's.
AirSet generate_air(const ExperimentSpec& spec, const RunKey& key, DataSet set);
/// The same into `w_m_s` and `h_m_s`, air_samples(spec, set) values each.
void generate_air_into(const ExperimentSpec& spec, const RunKey& key, DataSet set, double* w_m_s, double* h_m_s);

/// What the aircraft measures flying steadily through each air sample: `window` states per
/// air sample, sample-major (a0 s0, a0 s1, ..., a1 s0, ...), or, with ideal sensors (every
/// state of a window the same bits), one state per air sample standing for all of them
/// (states_per_sample). Sensor noise is seeded by (alpha, run, set); for the control set by
/// alpha alone, like its air.
std::vector<physics::FlightMeasurement> fly(const ExperimentSpec& spec, const RunKey& key, DataSet set,
                                            const AirSet& air);
/// The same into columns: `samples` air samples (w, h) flown into out, which has
/// samples * states_per_sample(spec) rows. The bits are fly()'s.
void fly_into(const ExperimentSpec& spec, const RunKey& key, DataSet set, const double* w_m_s, const double* h_m_s,
              std::size_t samples, const FlightColumnsOut& out);

/// States per air sample that fly() gives: the window, or 1 with ideal sensors.
std::size_t states_per_sample(const ExperimentSpec& spec);

/// Input matrix (one sample per column) of flown states (either form of fly(): `window`
/// states per sample, or one standing for all of them), read in place.
void input_matrix(const learning::FeatureSpec& spec, const FlightView& flown, Eigen::MatrixXd& x, std::size_t samples);
Eigen::MatrixXd input_matrix(const learning::FeatureSpec& spec, const FlightView& flown, std::size_t samples);
Eigen::MatrixXd input_matrix(const learning::FeatureSpec& spec, const std::vector<physics::FlightMeasurement>& flown,
                             std::size_t samples);

/// Trains a fresh network on a training set (truth w and its flown measurements).
learning::Classifier train_run(const ExperimentSpec& spec, const RunKey& key, const std::vector<double>& air_w_m_s,
                               const std::vector<physics::FlightMeasurement>& flown);

/// The control set's measurements at an alpha (shared by all its runs).
std::vector<physics::FlightMeasurement> control_flight(const ExperimentSpec& spec, std::size_t alpha_index);

/// Network outputs on the control set, one per evaluation w.
std::vector<double> evaluate_run(const learning::Classifier& classifier,
                                 const std::vector<physics::FlightMeasurement>& control_flown, std::size_t samples);

/// One run's training data (teacher w and flown states, as views: a worker points them into
/// the batch it received) and the control set it is evaluated on (raw inputs, input_matrix of
/// the control flight: the same for every run of an alpha, so built once).
struct RunData {
  RunKey key;
  const double* teacher_m_s = nullptr;  ///< the true w of each training sample
  std::size_t samples = 0;              ///< training samples (teacher values)
  FlightView flown;
  const Eigen::MatrixXd* control_inputs = nullptr;
};

/// Runs trained side by side in one lock-step block (learning/lockstep.h).
constexpr unsigned kDefaultLanes = 8;
struct LaneOptions {
  unsigned lanes = kDefaultLanes;
  std::optional<learning::Isa> isa;  ///< default: learning::default_isa()
  /// Asked before each step (a block of `lanes` runs; one run where runs train alone): false
  /// stops the call there, and it returns the outputs of the steps before it, fewer than the
  /// runs. Unset: every step runs. A caller that must stay responsive (a worker asked to stop
  /// mid-order) passes its whole order in one call and says here when to stop.
  std::function<bool()> go_on;
};

/// The seed of the sample order all runs of a sweep share (one permutation per epoch).
std::uint64_t order_seed(const ExperimentSpec& spec);

/// Trains and evaluates several runs, `lanes` at a time in lock-step: outputs[i] is
/// runs[i]'s over the control grid. Each run's numbers depend on its own data alone, never
/// on the others in the call, its lane, the lane count or the instruction set.
std::vector<std::vector<double>> train_and_evaluate(const ExperimentSpec& spec, const std::vector<RunData>& runs,
                                                    const LaneOptions& options = {});

/// All of it in one call: the outputs over the evaluation grid.
std::vector<double> execute_run(const ExperimentSpec& spec, const RunKey& key);
/// The trained network of one run, regenerated.
learning::Classifier regenerate_classifier(const ExperimentSpec& spec, const RunKey& key);

}  // namespace updraft::experiment
