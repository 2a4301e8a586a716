#include "experiment/plan.h"

#include <fmt/format.h>

#include <filesystem>
#include <map>
#include <stdexcept>

#include "util/error.h"

namespace updraft::experiment {

SweepPlan::SweepPlan(std::vector<ExperimentSpec> variants) : variants_(std::move(variants)) {
  if (variants_.empty()) throw InputError("a sweep needs at least one experiment file");
  std::map<std::string, std::string> seen;
  for (std::size_t v = 0; v < variants_.size(); ++v) {
    const auto& spec = variants_[v];
    std::string name = std::filesystem::path(spec.source).stem().string();
    if (name.empty()) name = spec.name();
    if (auto [it, fresh] = seen.emplace(name, spec.source); !fresh) {
      throw InputError(fmt::format("{} and {}: two experiments of one sweep named {}; their output folders would be "
                                   "the same",
                                   it->second, spec.source, name));
    }
    names_.push_back(std::move(name));
    first_alpha_.push_back(variant_of_alpha_.size());
    variant_of_alpha_.insert(variant_of_alpha_.end(), spec.alpha_deg.size(), v);
  }
}

std::vector<std::uint32_t> SweepPlan::runs_per_alpha() const {
  std::vector<std::uint32_t> out;
  out.reserve(alphas());
  for (std::size_t a = 0; a < alphas(); ++a) out.push_back(variants_[variant_of_alpha_[a]].runs());
  return out;
}

std::size_t SweepPlan::total_runs() const {
  std::size_t n = 0;
  for (const auto& spec : variants_) n += spec.total_runs();
  return n;
}

SweepPlan load_plan(const std::vector<std::string>& experiment_paths) {
  std::vector<ExperimentSpec> specs;
  specs.reserve(experiment_paths.size());
  for (const auto& path : experiment_paths) specs.push_back(load_experiment(path));
  return SweepPlan(std::move(specs));
}

std::string variant_out_dir(const SweepPlan& plan, std::size_t v, const std::string& out_dir, bool folder_per_experiment) {
  if (!folder_per_experiment) {
    if (plan.size() > 1) throw std::invalid_argument("variant_out_dir: several experiments need a folder each");
    return out_dir;
  }
  return (std::filesystem::path(out_dir) / plan.name(v)).string();
}

}  // namespace updraft::experiment
