#pragma once
/// The output folder of a sweep: results.pb / results.json, CSV tables, the exported model,
/// report.md and the PNG plots. Written into a staging folder that is renamed into place
/// only when complete, so an interrupted run never leaves a folder that looks finished.

#include <optional>
#include <string>

#include "experiment/sweep.h"

namespace updraft::experiment {

struct OutputOptions {
  bool plots = true;
  /// Interpreter with matplotlib; Debian's, since the first python3 on PATH may lack it.
  std::string python = "/usr/bin/python3";
  /// Free text for report.md: how the results were computed (in process, N workers).
  std::string how_computed = "in process";
};

/// The plotting script shipped with the sources (UPDRAFT_PLOT_SCRIPT overrides).
std::string plot_script_path();

/// Writes the complete folder at `out_dir` (replacing an older one). Throws on failure,
/// leaving `out_dir` as it was.
void write_output_folder(const ExperimentSpec& spec, SweepOutcome& outcome, const std::string& out_dir,
                         const OutputOptions& options);

/// A shipped experiment file (deploy/experiments/NAME.textproto of the sources).
std::string shipped_experiment(const std::string& name);
/// Sweeps `experiment` in process (no plots) into `out_root`/<its name>-model and returns the
/// path of the model it exports: how a command that needs a model gets one when given none.
std::string train_model(const std::string& experiment, const std::string& out_root);
/// Where a model trained for the output folder `out_dir` goes: beside it ("." when it has
/// no parent).
std::string model_root(const std::string& out_dir);
/// train_model of the shipped experiment `name` ("quick": the paper's neuron; "learned": the
/// learned detector) into model_root(`out_dir`): the model a command uses when given none.
std::string train_shipped_model(const std::string& name, const std::string& out_dir);

/// (Re)draws the PNG plots of an existing output folder from its results.json.
/// The results in `out_dir` when that folder is complete and was swept from exactly this
/// experiment (a study, or a plan of several experiments, keeps such a folder), else nullopt.
std::optional<results::SweepResults> finished_sweep(const ExperimentSpec& spec, const std::string& out_dir);

void draw_plots(const std::string& folder, const OutputOptions& options);

/// The report text (report.md) for the results.
std::string render_report(const ExperimentSpec& spec, const SweepOutcome& outcome, const OutputOptions& options);

}  // namespace updraft::experiment
