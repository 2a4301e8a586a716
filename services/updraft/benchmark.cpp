#include "benchmark.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "experiment/benchmark.h"
#include "experiment/output.h"
#include "report/benchmark_report.h"
#include "util/error.h"
#include "util/subprocess.h"

namespace updraft::cli {
namespace fs = std::filesystem;

namespace {

/// The checkout's commit (with "-dirty" where it has changes), or "unknown" outside one.
std::string source_commit() {
  try {
    SpawnOptions o;
    o.output = SpawnOptions::Output::kCapture;
    Subprocess git({"/usr/bin/git", "-C", UPDRAFT_SOURCE_DIR, "describe", "--always", "--dirty", "--abbrev=12"}, o);
    git.wait_for_stdout([](const std::string& s) { return s.find('\n') != std::string::npos; }, std::chrono::seconds(10));
    const int code = git.wait(std::chrono::seconds(10));
    std::string out = git.stdout_text();
    while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
    return code == 0 && !out.empty() ? out : "unknown";
  } catch (const std::exception&) {
    return "unknown";
  }
}

}  // namespace

int run_benchmark(const BenchmarkOptions& options) {
  const auto spec = experiment::load_benchmark(options.manifest);
  const std::string dir = options.out_dir.empty() ? "out/benchmark-" + spec.name : options.out_dir;
  std::vector<experiment::Candidate> candidates;
  std::vector<std::string> paths;
  if (options.models.empty()) {  // the manifest's candidates, trained (or found trained) beside the output
    for (const auto& c : spec.candidates) {
      paths.push_back(experiment::train_model(c, experiment::model_root(dir)));
      candidates.push_back({experiment::load_experiment(c).name(), learning::load_checkpoint(paths.back())});
    }
  }
  for (const auto& m : options.models) {
    const auto eq = m.find('=');
    const std::string path = eq == std::string::npos ? m : m.substr(eq + 1);
    std::string label = eq == std::string::npos ? fs::path(path).parent_path().filename().string() : m.substr(0, eq);
    if (label.empty()) label = "learned";
    if (!fs::is_regular_file(path)) throw InputError(fmt::format("--model {}: '{}' is not a readable file", m, path));
    paths.push_back(path);
    candidates.push_back({label, learning::load_checkpoint(path)});
  }
  spdlog::info("benchmark {}: {} learned model(s), {} sets; every method's settings from {}'s validation flights", spec.name,
               candidates.size(), spec.sets.size(), spec.training.source);
  const auto t0 = std::chrono::steady_clock::now();
  const auto result = experiment::run_benchmark(spec, candidates);
  for (std::size_t m = 0; m < result.tunings.size(); ++m)
    spdlog::info("  {:12} {} (validation cost {:.0f} s/h)", result.labels[m], result.tunings[m].setting,
                 result.tunings[m].judged.cost);
  spdlog::info("  the validation flights choose {}", result.labels[experiment::hand_made_methods().size() + result.chosen]);
  report::write_benchmark_report(spec, result, {options.manifest, paths, source_commit()}, dir);
  spdlog::info("benchmark {} done in {:.0f} s; report in {}/benchmark.md; the settings chosen in {}/settings-*.textproto "
               "(updraft flight --settings FILE)",
               spec.name, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), dir, dir);
  return 0;
}

namespace {

CommandRun add_benchmark(CLI::App& app) {
  auto options = std::make_shared<BenchmarkOptions>();
  auto* c = app.add_subcommand("benchmark", "judge a frozen learned detector and the hand-made methods once on held-out sets");
  options->manifest = std::string(UPDRAFT_SOURCE_DIR) + "/deploy/benchmark.textproto";
  c->add_option("manifest", options->manifest, "benchmark manifest (schema: Benchmark in idl/experiment.proto)")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  c->add_option("--model", options->models,
                "a learned detector's checkpoint, LABEL=PATH or PATH; repeat to judge several, which the validation flights "
                "choose between (default: train the manifest's candidates first)");
  c->add_option("--out", options->out_dir, "output folder (default out/benchmark-<name>)");
  return [options] { return run_benchmark(*options); };
}

[[maybe_unused]] const bool kBenchmarkRegistered = register_command({150, "benchmark", add_benchmark});

}  // namespace

}  // namespace updraft::cli
