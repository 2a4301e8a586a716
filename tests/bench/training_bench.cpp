// Training-rate benchmark: delta-rule sample updates per second on one core, for the
// paper's network (64 inputs, one tanh neuron) and a whole train/evaluate run.
// Prints figures; it is not a test. Run through scripts/bench.
#include <benchmark/benchmark.h>

#include "experiment/config.h"
#include "experiment/run.h"
#include "learning/neuron.h"
#include "util/rng.h"

namespace {

void BM_DeltaRuleUpdates(benchmark::State& state) {
  const auto inputs = static_cast<Eigen::Index>(state.range(0));
  constexpr Eigen::Index kSamples = 200;
  updraft::Rng rng(1);
  Eigen::MatrixXd x(inputs, kSamples);
  Eigen::VectorXd t(kSamples);
  for (Eigen::Index j = 0; j < kSamples; ++j) {
    for (Eigen::Index i = 0; i < inputs; ++i) x(i, j) = rng.normal();
    t(j) = x(0, j) > 0 ? 1.0 : -1.0;
  }
  updraft::learning::TanhNeuron n(inputs);
  n.randomise(rng, 0.1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(updraft::learning::train(n, x, t, {1, 0.01}, rng));
  }
  state.SetItemsProcessed(state.iterations() * kSamples);
  state.counters["updates_per_s"] = benchmark::Counter(static_cast<double>(state.iterations() * kSamples),
                                                       benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DeltaRuleUpdates)->Arg(64)->Arg(16);

void BM_PaperRun(benchmark::State& state) {
  const auto spec = updraft::experiment::load_experiment(UPDRAFT_SOURCE_DIR "/deploy/experiments/paper.textproto");
  std::uint32_t run = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(updraft::experiment::execute_run(spec, {4, run++ % spec.runs()}));
  }
  state.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PaperRun)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
