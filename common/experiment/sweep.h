#pragma once
/// The paper's sweep: for each alpha, R repeated runs; then aggregation and the choice of
/// the model to export. `finish_sweep` is shared by the in-process sweep and the farm.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "experiment/aggregate.h"
#include "experiment/config.h"
#include "experiment/run.h"
#include "learning/classifier.h"

namespace updraft::experiment {

/// outputs[alpha_index][run_index][w_index]
using SweepOutputs = std::vector<std::vector<std::vector<double>>>;

struct SweepOutcome {
  results::SweepResults results;
  learning::Model model;  ///< the exported network (see select_export_run)
};

/// Which run's network the sweep exports: at the alpha whose median zone is narrowest
/// (the angle where the detector is sharpest), the run whose own zone width is the median
/// of that alpha's runs, i.e. a typical network rather than the luckiest one.
RunKey select_export_run(const ExperimentSpec& spec, const std::vector<results::AlphaResult>& per_alpha,
                         const SweepOutputs& outputs);

/// Aggregates complete outputs and regenerates the exported model.
SweepOutcome finish_sweep(const ExperimentSpec& spec, const SweepOutputs& outputs);
/// The same, with every alpha aggregated already (aggregate_alpha of each, in order: the
/// farm aggregates an alpha as soon as its last run is in, while the others are computed).
/// Not for a learned experiment, which has no alphas to aggregate (std::invalid_argument).
SweepOutcome finish_sweep(const ExperimentSpec& spec, const SweepOutputs& outputs,
                          std::vector<results::AlphaResult> per_alpha);

/// A sweep aggregated alpha by alpha as its runs come in, in any order (a farm's: each alpha
/// as soon as its last run is in, while the workers compute the others), finished with the
/// bytes finish_sweep gives. A learned experiment has no alphas: nothing is ever ready and
/// finish() is finish_sweep.
class AheadAggregation {
 public:
  explicit AheadAggregation(const ExperimentSpec& spec);
  /// A run of `alpha` was counted (once per run: not a duplicate, not an integrity error).
  void counted(std::size_t alpha);
  /// An alpha whose runs are all in and that is not aggregated yet, if any.
  std::optional<std::size_t> ready() const;
  /// Whether its alphas are aggregated one by one as they come in: not a learned detector's,
  /// whose runs are judged together once all are in (finish).
  bool per_alpha() const { return !spec_.learned(); }
  /// Aggregates `alpha` from its outputs (outputs[alpha][run], all in).
  void aggregate(std::size_t alpha, const std::vector<std::vector<double>>& outputs_by_run);
  std::size_t aggregated() const { return aggregated_count_; }
  /// Aggregates the alphas left (all runs must be in: std::logic_error) and finishes the sweep.
  SweepOutcome finish(const SweepOutputs& outputs);

 private:
  const ExperimentSpec& spec_;
  std::vector<std::uint32_t> done_;
  std::vector<std::optional<results::AlphaResult>> per_alpha_;
  std::size_t aggregated_count_ = 0;
};

using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;

/// Runs every (alpha, run) in this process, in order, on this thread, `lanes.lanes` runs at
/// a time in lock-step. Returns false (and leaves `outputs` partial) when `stop` was raised
/// (asked between blocks; `lanes.go_on` is not used).
bool run_all_in_process(const ExperimentSpec& spec, SweepOutputs& outputs, const ProgressFn& progress,
                        const std::atomic<bool>& stop, const LaneOptions& lanes = {});

}  // namespace updraft::experiment
