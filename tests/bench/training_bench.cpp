// Training-rate benchmark: delta-rule sample updates per second on one core, for the
// paper's network (64 inputs, one tanh neuron), each instruction set's lock-step kernel at
// several lane counts beside the scalar per-run loop (one lane at a time), and whole runs.
// Prints figures; it is not a test. Run through scripts/bench.
#include <benchmark/benchmark.h>

#include "experiment/config.h"
#include "experiment/run.h"
#include "learning/lockstep.h"
#include "util/rng.h"

namespace {

using updraft::learning::Isa;

/// A block of `lanes` random runs of 200 samples x 64 inputs, 100 epochs (the paper preset's)
/// per iteration, as a sweep calls the kernel. With
/// `sparse`, 48 of the 64 inputs are 0, as the paper's ideal sensors leave them after
/// standardisation (only V_Y and gamma vary), and the kernels skip them.
void train_rate(benchmark::State& state, Isa isa, bool sparse) {
  if (!updraft::learning::isa_supported(isa)) {
    state.SkipWithError("this CPU lacks the instruction set");
    return;
  }
  const auto lanes = static_cast<std::size_t>(state.range(0));
  const std::size_t inputs = 64, samples = 200;
  updraft::Rng rng(1);
  updraft::learning::LaneBlock x(lanes, inputs, samples);
  for (std::size_t s = 0; s < samples; ++s) {
    for (std::size_t i = 0; i < inputs; ++i) {
      for (std::size_t l = 0; l < lanes; ++l) x.at(s, i, l) = sparse && i % 8 != 3 && i % 8 != 7 ? 0.0 : rng.normal();
    }
  }
  updraft::learning::LaneVector t(samples * lanes);
  for (std::size_t s = 0; s < samples; ++s) {
    for (std::size_t l = 0; l < lanes; ++l) t[s * lanes + l] = x.at(s, 3, l) > 0 ? 1.0 : -1.0;
  }
  updraft::learning::LaneNetwork net(lanes, inputs);
  for (double& w : net.w) w = rng.uniform(-0.1, 0.1);
  constexpr unsigned kEpochs = 100;
  const auto order = updraft::learning::epoch_order(7, kEpochs, samples);
  for (auto _ : state) {
    updraft::learning::train_lanes(isa, x, t, net, order, 0.01);
    benchmark::DoNotOptimize(net.w.data());
  }
  state.counters["updates_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * kEpochs * samples * lanes), benchmark::Counter::kIsRate);
}
void BM_Train(benchmark::State& state, Isa isa) { train_rate(state, isa, false); }
void BM_TrainPaperInputs(benchmark::State& state, Isa isa) { train_rate(state, isa, true); }
BENCHMARK_CAPTURE(BM_Train, scalar_per_run, Isa::kScalarFma)->Arg(1);
BENCHMARK_CAPTURE(BM_Train, portable, Isa::kPortable)->Arg(8);
BENCHMARK_CAPTURE(BM_Train, avx2, Isa::kAvx2)->Arg(8)->Arg(16);
BENCHMARK_CAPTURE(BM_Train, avx512, Isa::kAvx512)->Arg(8)->Arg(16)->Arg(32);
BENCHMARK_CAPTURE(BM_TrainPaperInputs, scalar_per_run, Isa::kScalarFma)->Arg(1);
BENCHMARK_CAPTURE(BM_TrainPaperInputs, avx512, Isa::kAvx512)->Arg(8)->Arg(16)->Arg(32);

/// Whole paper runs (data, flight, standardisation, training, evaluation), 16 at a time.
void BM_PaperRuns(benchmark::State& state) {
  const auto spec = updraft::experiment::load_experiment(UPDRAFT_SOURCE_DIR "/deploy/experiments/paper.textproto");
  const auto control = updraft::experiment::input_matrix(spec.features, updraft::experiment::control_flight(spec, 4), spec.w_eval_m_s.size());
  const std::uint32_t n = static_cast<std::uint32_t>(state.range(0));
  std::uint32_t next = 0;
  for (auto _ : state) {
    std::vector<updraft::experiment::AirSet> air(n);
    std::vector<std::vector<updraft::physics::FlightMeasurement>> flown(n);
    std::vector<updraft::experiment::RunData> runs(n);
    for (std::uint32_t i = 0; i < n; ++i) {
      const updraft::experiment::RunKey key{4, next++ % spec.runs()};
      air[i] = updraft::experiment::generate_air(spec, key, updraft::experiment::DataSet::kTraining);
      flown[i] = updraft::experiment::fly(spec, key, updraft::experiment::DataSet::kTraining, air[i]);
      runs[i] = {key, air[i].vertical_m_s.data(), air[i].vertical_m_s.size(), updraft::experiment::FlightView::of(flown[i]), &control};
    }
    benchmark::DoNotOptimize(updraft::experiment::train_and_evaluate(spec, runs, {n, std::nullopt, {}}));
  }
  state.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(state.iterations() * n), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PaperRuns)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
