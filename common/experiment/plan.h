#pragma once
/// What one distributed sweep computes: one experiment, or several (the variants of a
/// study) swept together. On the wire a run is (alpha index, run index) with the alpha
/// index counted over the plan's variants in order, so that variant v's alpha a is
/// first_alpha(v) + a; every stage maps it back to the variant's own experiment and its
/// own run key, so a variant's numbers are the same bits as when it is swept alone. An
/// order never mixes variants (their data shapes differ).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "experiment/config.h"
#include "experiment/run_key.h"

namespace updraft::experiment {

class SweepPlan {
 public:
  /// `variants` in order; a variant's name is its experiment file's stem. Throws
  /// InputError for no variant or two with the same name.
  explicit SweepPlan(std::vector<ExperimentSpec> variants);

  std::size_t size() const { return variants_.size(); }
  const ExperimentSpec& variant(std::size_t v) const { return variants_.at(v); }
  const std::vector<ExperimentSpec>& variants() const { return variants_; }
  const std::string& name(std::size_t v) const { return names_.at(v); }

  /// Alphas over all variants.
  std::size_t alphas() const { return variant_of_alpha_.size(); }
  std::size_t first_alpha(std::size_t v) const { return first_alpha_.at(v); }
  /// The variant of a plan-wide alpha index (< alphas()).
  std::size_t variant_of(std::size_t alpha) const { return variant_of_alpha_.at(alpha); }
  /// The variant's own key of a plan-wide one, and back.
  RunKey local(const RunKey& key) const { return {key.alpha_index - first_alpha_.at(variant_of(key.alpha_index)), key.run_index}; }
  RunKey global(std::size_t v, const RunKey& key) const { return {first_alpha_.at(v) + key.alpha_index, key.run_index}; }
  /// Runs per plan-wide alpha, and the variant of each (what the coordinator shards).
  std::vector<std::uint32_t> runs_per_alpha() const;
  const std::vector<std::size_t>& variant_of_alpha() const { return variant_of_alpha_; }
  std::size_t total_runs() const;

 private:
  std::vector<ExperimentSpec> variants_;
  std::vector<std::string> names_;
  std::vector<std::size_t> first_alpha_;
  std::vector<std::size_t> variant_of_alpha_;
};

/// Loads each experiment file in order (load_experiment's errors).
SweepPlan load_plan(const std::vector<std::string>& experiment_paths);

/// Where variant `v`'s output folder goes: `out_dir`/<variant name> with
/// `folder_per_experiment`, else `out_dir` itself (a plan of one experiment only). Its run
/// log lives beside it, in <folder>.state.
std::string variant_out_dir(const SweepPlan& plan, std::size_t v, const std::string& out_dir, bool folder_per_experiment);

}  // namespace updraft::experiment
