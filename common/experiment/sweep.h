#pragma once
/// The paper's sweep: for each alpha, R repeated runs; then aggregation and the choice of
/// the model to export. `finish_sweep` is shared by the in-process sweep and the farm.

#include <atomic>
#include <functional>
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

using ProgressFn = std::function<void(std::size_t done, std::size_t total)>;

/// Runs every (alpha, run) in this process, in order, on this thread, `lanes.lanes` runs at
/// a time in lock-step. Returns false (and leaves `outputs` partial) when `stop` was raised.
bool run_all_in_process(const ExperimentSpec& spec, SweepOutputs& outputs, const ProgressFn& progress,
                        const std::atomic<bool>& stop, const LaneOptions& lanes = {});

}  // namespace updraft::experiment
