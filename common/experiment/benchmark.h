#pragma once
/// A benchmark held out by construction (`updraft benchmark FILE`): a manifest names the
/// detector-training experiment and the held-out sets; every method (netto, the locator, the
/// EKF, the learned detector) gets the same threshold and hysteresis search on that
/// experiment's validation flights (experiment/tuning.h), then is judged once on each set:
/// simulated flights from the set's own seed (a field of thermals of their own per flight),
/// open loop against the truth and, where asked, closed loop (one rule for every method, and
/// each method's own), and real logs against the polar-free yardstick. Differences from the
/// best hand-made method of each set are paired (the same flights) with bootstrap intervals.
/// Pure: no DDS, no I/O but reading the manifest, its scenarios and real logs.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "simulation/bootstrap.h"
#include "simulation/compare.h"
#include "experiment/config.h"
#include "experiment/tuning.h"
#include "flightlog/yardstick.h"
#include "learning/classifier.h"

namespace updraft::experiment {

struct BenchmarkSetSpec {
  std::string name, what;
  bool real = false;
  // Simulated:
  std::string scenario_path, overrides;
  std::optional<ExperimentSpec> scenario;  ///< with the overrides
  config::LearnedSource flights;
  std::uint64_t seed = 0;
  unsigned closed_loop_gliders = 0;
  // Real:
  std::string real_flights_dir;
  std::vector<std::string> real_logs;  ///< the folder's .igc files, sorted, but for the validation logs
  std::vector<std::string> validation_logs;  ///< those that choose the settings for real logs
  bool missing = false;                ///< skip_if_missing and the folder is not there: left out
};

struct BenchmarkSpec {
  std::string path, name;
  ExperimentSpec training;
  std::vector<std::string> candidates;  ///< detector-training experiments (paths), the training's first by default
  std::vector<BenchmarkSetSpec> sets;
  std::uint64_t bootstrap_seed = 0;
  unsigned bootstrap_resamples = 2000;
};

/// Reads and checks a manifest. Throws InputError naming the file and the field for a bad
/// one, and, in one line naming both, for a set that is also a training or validation
/// source of its training experiment (the same scenario flown from the same seed) or a set
/// named twice.
BenchmarkSpec load_benchmark(const std::string& path);

/// The hand-made methods judged, in order (the learned models after them).
std::vector<detection::Method> hand_made_methods();

/// A learned detector's checkpoint, frozen, and what to call it ("learned", ...).
struct Candidate {
  std::string label;
  learning::Model model;
};

struct BenchmarkMethod {
  std::string label;  ///< "netto", ..., or a candidate's label
  detection::Method method = detection::Method::kNetto;
  bool hand_made = true;
  // Open loop on simulated flights, against the truth:
  Judged judged;
  std::vector<Judged> per_flight;
  /// Paired differences from the set's best hand-made method (negative: fewer, better).
  simulation::Interval cost_diff, false_alarms_diff, delay_diff;
  // Closed loop: one rule for all, each method's own; gain per hour's paired difference.
  std::optional<simulation::MethodComparison> common, own;
  simulation::Interval gain_diff;
  // Real flights, against the yardstick, with the settings of the simulated validation
  // flights, on every log of the folder (its validation logs too: none chose these settings):
  flightlog::YardstickScore real;
  std::size_t flights_over_80 = 0;  ///< flights where "rising" is more than 80 % of its calls
  /// Where the set has validation logs: the settings they choose, and on the other logs each
  /// method with those and with the simulated flights' settings.
  std::optional<RealTuning> real_tuning;
  RealJudged real_tuned, real_untuned;
  /// And the settings the validation logs choose by the real-log targets' own rule
  /// (tune_on_real_to_target: the fewest false starts among those calling 90 % of their
  /// thermals with no log over 80 % "rising"), judged on the other logs.
  std::optional<RealTuning> real_target_tuning;
  RealJudged real_target_tuned;
};

struct BenchmarkSet {
  std::string name, what;
  bool real = false;
  bool missing = false;  ///< left out: its folder is not there
  std::size_t flights = 0;
  double hours = 0.0;
  std::vector<BenchmarkMethod> methods;
  std::size_t best_hand_made = 0;         ///< index: least open-loop cost (real: fewest false starts per hour)
  std::vector<std::string> validation_logs;  ///< real: the file names that tuned it (counted in flights and hours)
  double validation_hours = 0.0;
  std::size_t held_out_flights = 0;  ///< real: the others
  double held_out_hours = 0.0;
  std::optional<std::size_t> best_closed;  ///< index: most climb per hour under the common rule
};

struct BenchmarkResult {
  std::vector<std::string> labels;  ///< the methods: hand-made, then each candidate
  std::vector<std::string> model_ids;  ///< each candidate's
  std::vector<Tuning> tunings;  ///< per method, on the validation flights
  /// The candidate the validation flights choose (least tuned validation cost): what ships.
  std::size_t chosen = 0;
  /// Index (labels, tunings) of that candidate once more, at tuned netto's operating point:
  /// its setting the one with the fewest false alarms on the validation flights among those
  /// that miss no more cores than tuned netto there and are on average no later into one
  /// (tune_method's `at`); on real logs likewise against netto's real-log setting. The
  /// targets' "fewer false alarms at the same or less delay", chosen on validation alone.
  std::optional<std::size_t> at_netto;
  double validation_hours = 0.0;
  std::size_t validation_flights = 0;
  std::vector<BenchmarkSet> sets;
};

/// Judges the candidates (learned detectors' checkpoints, frozen) and the hand-made methods.
BenchmarkResult run_benchmark(const BenchmarkSpec& spec, const std::vector<Candidate>& candidates);

/// The settings that ship, as a settings file's entries (experiment/detector_settings.h):
/// each hand-made method's and the chosen candidate's (as "learned"), chosen on the
/// validation flights; and, where a real set has validation logs, those its logs chose.
config::DetectorSettings simulated_settings(const BenchmarkSpec& spec, const BenchmarkResult& r);
/// `by_target`: those the validation logs chose by the real-log targets' rule.
std::optional<config::DetectorSettings> real_settings(const BenchmarkResult& r, bool by_target = false);

}  // namespace updraft::experiment
