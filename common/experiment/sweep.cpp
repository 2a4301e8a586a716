#include "experiment/sweep.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>
#include <stdexcept>

#include "experiment/learned.h"
#include "experiment/run.h"

namespace updraft::experiment {

RunKey select_export_run(const ExperimentSpec& spec, const std::vector<results::AlphaResult>& per_alpha,
                         const SweepOutputs& outputs) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < per_alpha.size(); ++i) {
    if (headline_zone(spec, per_alpha[i]).width_m_s() < headline_zone(spec, per_alpha[best]).width_m_s()) best = i;
  }
  const auto& runs = outputs.at(best);
  std::vector<std::pair<double, std::uint32_t>> widths;
  for (std::uint32_t r = 0; r < runs.size(); ++r) widths.emplace_back(run_zone_width_m_s(spec, runs[r]), r);
  std::sort(widths.begin(), widths.end());
  return RunKey{best, widths[(widths.size() - 1) / 2].second};
}

SweepOutcome finish_sweep(const ExperimentSpec& spec, const SweepOutputs& outputs) {
  if (spec.learned()) {
    auto learned = finish_learned(spec, outputs.at(0));
    SweepOutcome out;
    out.results = assemble_results(spec, {});
    *out.results.mutable_learned() = std::move(learned.results);
    out.model.detector = std::move(learned.model);
    out.model.provenance = {spec.name(), spec.proto.sweep().seed(), 0.0, learned.chosen_run,
                            "the run whose calls on the validation flights would cost a pilot the least soaring time"};
    return out;
  }
  std::vector<results::AlphaResult> per_alpha;
  for (std::size_t i = 0; i < spec.alpha_deg.size(); ++i) per_alpha.push_back(aggregate_alpha(spec, i, outputs.at(i)));
  return finish_sweep(spec, outputs, std::move(per_alpha));
}

SweepOutcome finish_sweep(const ExperimentSpec& spec, const SweepOutputs& outputs,
                          std::vector<results::AlphaResult> per_alpha) {
  if (spec.learned()) throw std::invalid_argument("finish_sweep: a learned experiment has no alphas to aggregate");
  if (per_alpha.size() != spec.alpha_deg.size()) throw std::invalid_argument("finish_sweep: one aggregate per alpha");
  const RunKey pick = select_export_run(spec, per_alpha, outputs);
  SweepOutcome out;
  out.model.classifier = regenerate_classifier(spec, pick);
  out.model.provenance = {spec.name(), spec.proto.sweep().seed(), spec.alpha_deg[pick.alpha_index], pick.run_index,
                          "median-zone run at the alpha with the narrowest median zone of uncertainty"};
  out.results = assemble_results(spec, std::move(per_alpha));
  return out;
}

AheadAggregation::AheadAggregation(const ExperimentSpec& spec)
    : spec_(spec), done_(spec.alpha_deg.size(), 0), per_alpha_(spec.alpha_deg.size()) {}

void AheadAggregation::counted(std::size_t alpha) {
  if (alpha >= done_.size() || done_[alpha] >= spec_.runs()) {
    throw std::logic_error(fmt::format("AheadAggregation: a run of alpha {} more than it has", alpha));
  }
  ++done_[alpha];
}

std::optional<std::size_t> AheadAggregation::ready() const {
  if (spec_.learned()) return std::nullopt;
  for (std::size_t a = 0; a < done_.size(); ++a) {
    if (!per_alpha_[a] && done_[a] == spec_.runs()) return a;
  }
  return std::nullopt;
}

void AheadAggregation::aggregate(std::size_t alpha, const std::vector<std::vector<double>>& outputs_by_run) {
  if (spec_.learned() || alpha >= done_.size() || done_[alpha] < spec_.runs()) {
    throw std::logic_error(fmt::format("AheadAggregation: alpha {} is not all in", alpha));
  }
  if (per_alpha_[alpha]) return;
  per_alpha_[alpha] = aggregate_alpha(spec_, alpha, outputs_by_run);
  ++aggregated_count_;
}

SweepOutcome AheadAggregation::finish(const SweepOutputs& outputs) {
  if (spec_.learned()) return finish_sweep(spec_, outputs);
  std::vector<results::AlphaResult> all;
  for (std::size_t a = 0; a < per_alpha_.size(); ++a) {
    if (!per_alpha_[a]) aggregate(a, outputs.at(a));
    all.push_back(std::move(*per_alpha_[a]));
  }
  per_alpha_.assign(per_alpha_.size(), std::nullopt);
  aggregated_count_ = 0;
  return finish_sweep(spec_, outputs, std::move(all));
}

bool run_all_in_process(const ExperimentSpec& spec, SweepOutputs& outputs, const ProgressFn& progress,
                        const std::atomic<bool>& stop, const LaneOptions& lanes) {
  outputs.assign(spec.alpha_deg.size(), std::vector<std::vector<double>>(spec.runs()));
  std::size_t done = 0;
  const std::size_t total = spec.total_runs();
  const std::uint32_t per_block = std::max(1u, lanes.lanes);
  if (spec.learned()) {  // runs that simulate their own flights
    for (std::uint32_t r = 0; r < spec.runs(); ++r) {
      if (stop.load(std::memory_order_relaxed)) return false;
      outputs[0][r] = learned_run(spec, r);
      if (progress) progress(r + 1, total);
    }
    return true;
  }
  // The farm's layout: each run's air and its flight states in columns, read in place by
  // the kernel. The buffers are reused from block to block.
  const std::size_t samples = air_samples(spec, DataSet::kTraining);
  std::vector<AirSet> air(per_block);
  std::vector<FlightTable> flown(per_block);
  for (std::size_t a = 0; a < spec.alpha_deg.size(); ++a) {
    const auto control = input_matrix(spec.features, control_flight(spec, a), air_samples(spec, DataSet::kControl));  // the same for every run of this alpha
    for (std::uint32_t r0 = 0; r0 < spec.runs(); r0 += per_block) {
      if (stop.load(std::memory_order_relaxed)) return false;
      const std::uint32_t n = std::min(per_block, spec.runs() - r0);
      std::vector<RunData> runs(n);
      for (std::uint32_t i = 0; i < n; ++i) {
        const RunKey key{a, r0 + i};
        air[i].vertical_m_s.resize(samples);
        air[i].horizontal_m_s.resize(samples);
        generate_air_into(spec, key, DataSet::kTraining, air[i].vertical_m_s.data(), air[i].horizontal_m_s.data());
        flown[i].resize(samples * states_per_sample(spec));
        fly_into(spec, key, DataSet::kTraining, air[i].vertical_m_s.data(), air[i].horizontal_m_s.data(), samples,
                 flown[i].out());
        runs[i] = {key, air[i].vertical_m_s.data(), samples, flown[i].view(), &control};
      }
      auto y = train_and_evaluate(spec, runs, {lanes.lanes, lanes.isa, {}});  // a block at a time: `stop` is asked here
      for (std::uint32_t i = 0; i < n; ++i) outputs[a][r0 + i] = std::move(y[i]);
      done += n;
      if (progress) progress(done, total);
    }
  }
  return true;
}

}  // namespace updraft::experiment
