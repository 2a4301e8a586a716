// `updraft sweep --in-process [EXPERIMENT] [--out DIR]`: the paper's sweep in this process.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <memory>

#include "command.h"
#include "experiment/config.h"
#include "experiment/output.h"
#include "experiment/sweep.h"
#include "util/progress.h"

namespace updraft::cli {
namespace {

std::atomic<bool> g_stop{false};  // the one global: signal -> stop() bridge

extern "C" void on_signal(int) { g_stop.store(true); }

struct SweepOptions {
  std::string experiment = kDefaultExperiment;
  std::string out_dir;
  bool in_process = false;
  bool no_plots = false;
  unsigned lanes = experiment::kDefaultLanes;
};

int sweep_in_process(const SweepOptions& options) {
  using namespace updraft::experiment;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto spec = load_experiment(options.experiment);
  const std::string out_dir = options.out_dir.empty() ? default_out_dir(spec.name()) : options.out_dir;
  const auto isa = learning::default_isa();
  spdlog::info("sweep {}: {} alphas x {} runs, in process, {} runs at a time in lock-step ({} kernel)", spec.name(),
               spec.alpha_deg.size(), spec.runs(), options.lanes, learning::isa_name(isa));
  ProgressBar bar("sweep " + spec.name());
  const auto t0 = std::chrono::steady_clock::now();
  SweepOutputs outputs;
  const bool complete = run_all_in_process(
      spec, outputs, [&](std::size_t done, std::size_t total) { bar.update(done, total); }, g_stop, {options.lanes, isa, {}});
  bar.finish();
  if (!complete) {
    spdlog::warn("interrupted: nothing written to {}", out_dir);
    return 130;
  }
  const double sweep_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto outcome = finish_sweep(spec, outputs);
  OutputOptions output;
  output.plots = !options.no_plots;
  write_output_folder(spec, outcome, out_dir, output);
  spdlog::info("sweep {} done in {:.1f} s ({:.1f} runs/s); results in {}", spec.name(), sweep_s,
               static_cast<double>(spec.total_runs()) / sweep_s, out_dir);
  return 0;
}

CommandRun add_sweep(CLI::App& app) {
  auto options = std::make_shared<SweepOptions>();
  auto* c = app.add_subcommand("sweep", "run the paper's sweep and write its output folder");
  c->add_option("experiment", options->experiment, "experiment file (Protobuf text format)")->capture_default_str();
  c->add_option("--out", options->out_dir, "output folder (default out/<experiment name>)");
  c->add_flag("--in-process", options->in_process, "run every train/evaluate run in this process");
  c->add_flag("--no-plots", options->no_plots, "skip the PNG plots");
  c->add_option("--lanes", options->lanes, "runs trained together in lock-step (same results for any count)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 4096u));
  return [options] {
    if (!options->in_process) {
      spdlog::error("sweep: add --in-process, or use `updraft run` for the distributed sweep");
      return 2;
    }
    return sweep_in_process(*options);
  };
}

[[maybe_unused]] const bool kSweepRegistered = register_command({10, "sweep", add_sweep});

}  // namespace
}  // namespace updraft::cli
