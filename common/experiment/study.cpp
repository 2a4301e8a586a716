#include "experiment/study.h"

#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "experiment.pb.h"
#include "experiment/aggregate.h"
#include "util/error.h"
#include "util/text_file.h"

namespace updraft::experiment {

namespace {

namespace pb = google::protobuf;

/// Where `overrides` sets a repeated field, the base's list is cleared first, so that the
/// variant's list replaces it rather than being appended (MergeFrom appends).
void clear_replaced_lists(pb::Message& base, const pb::Message& overrides) {
  const auto* r = overrides.GetReflection();
  std::vector<const pb::FieldDescriptor*> fields;
  r->ListFields(overrides, &fields);
  for (const auto* f : fields) {
    if (f->is_repeated()) {
      base.GetReflection()->ClearField(&base, f);
    } else if (f->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      clear_replaced_lists(*base.GetReflection()->MutableMessage(&base, f), r->GetMessage(overrides, f));
    }
  }
}

}  // namespace

std::optional<std::string> apply_overrides(config::Experiment& base, const std::string& overrides) {
  if (overrides.empty()) return std::nullopt;
  config::Experiment change;
  if (auto error = parse_text_format(overrides, change)) return error;
  clear_replaced_lists(base, change);
  base.MergeFrom(change);
  return std::nullopt;
}

StudySpec load_study(const std::string& path) {
  config::Study study;
  if (const auto error = parse_text_format(read_text_file(path, "study file"), study))
    throw InputError(fmt::format("{}:{}", path, *error));
  if (!study.has_base()) throw InputError(fmt::format("{}: base: missing (the experiment file the study varies)", path));
  const auto dir = std::filesystem::path(path).parent_path();
  const std::string base_path = (dir / study.base()).string();
  const std::string base_text = read_text_file(base_path, "base experiment (study field base)");
  config::Experiment base;
  if (const auto error = parse_text_format(base_text, base))
    throw InputError(fmt::format("{}: base: {}:{}", path, base_path, *error));
  const std::string base_dir = std::filesystem::path(base_path).parent_path().string();

  StudySpec s;
  s.name = study.has_name() ? study.name() : std::filesystem::path(path).stem().string();
  s.source = path;
  s.base = std::filesystem::path(base_path).lexically_normal().string();
  auto make = [&](const std::string& axis, const std::string& name, const std::string& overrides) {
    config::Experiment merged = base;
    if (const auto error = apply_overrides(merged, overrides))
      throw InputError(fmt::format("{}: variant {}: overrides: {}", path, name, *error));
    std::string text;
    pb::TextFormat::PrintToString(merged, &text);
    StudyVariantSpec v;
    v.axis = axis;
    v.name = name;
    v.overrides = overrides;
    // Errors name the study file and the variant, as the experiment's source.
    v.spec = parse_experiment(text, fmt::format("{} (variant {})", path, name), base_dir);
    s.variants.push_back(std::move(v));
  };
  make("", "base", "");
  std::set<std::string> names{"base"};
  static const std::regex kName("[A-Za-z0-9_-]{1,64}");
  std::map<std::string, const config::StudyAxis*> axes;
  for (int a = 0; a < study.axis_size(); ++a) {
    const auto& axis = study.axis(a);
    if (!axis.has_name()) throw InputError(fmt::format("{}: axis[{}].name: missing", path, a));
    for (int i = 0; i < axis.variant_size(); ++i) {
      const auto& v = axis.variant(i);
      if (!std::regex_match(v.name(), kName))
        throw InputError(fmt::format("{}: axis {} variant[{}].name: '{}' must be 1 ... 64 of A-Z a-z 0-9 - _", path,
                                     axis.name(), i, v.name()));
      if (!names.insert(v.name()).second)
        throw InputError(fmt::format("{}: axis {} variant {}: the name is used twice", path, axis.name(), v.name()));
      make(axis.name(), v.name(), v.overrides());
    }
    if (!axes.emplace(axis.name(), &axis).second)
      throw InputError(fmt::format("{}: axis {}: the name is used twice", path, axis.name()));
  }
  for (int g = 0; g < study.grid_size(); ++g) {
    const auto& grid = study.grid(g);
    if (!grid.has_name()) throw InputError(fmt::format("{}: grid[{}].name: missing", path, g));
    if (grid.axis_size() < 2) throw InputError(fmt::format("{}: grid {}: name two axes or more", path, grid.name()));
    std::vector<const config::StudyAxis*> on;
    for (const auto& a : grid.axis()) {
      const auto it = axes.find(a);
      if (it == axes.end()) throw InputError(fmt::format("{}: grid {}: no axis named '{}'", path, grid.name(), a));
      if (it->second->variant_size() == 0) throw InputError(fmt::format("{}: grid {}: axis {} has no variant", path, grid.name(), a));
      on.push_back(it->second);
    }
    // Every combination, the last axis varying fastest.
    std::vector<int> pick(on.size(), 0);
    for (bool more = true; more;) {
      std::string name;
      for (std::size_t k = 0; k < on.size(); ++k) name += (k ? "__" : "") + on[k]->variant(pick[k]).name();
      if (name.size() > 128) throw InputError(fmt::format("{}: grid {}: variant {} has a name over 128 characters", path, grid.name(), name));
      if (!names.insert(name).second)
        throw InputError(fmt::format("{}: grid {} variant {}: the name is used twice", path, grid.name(), name));
      // Applied one axis after the other, so that a later axis's list replaces an earlier's.
      std::string merged_overrides;
      config::Experiment change;
      for (std::size_t k = 0; k < on.size(); ++k) {
        if (const auto error = apply_overrides(change, on[k]->variant(pick[k]).overrides()))
          throw InputError(fmt::format("{}: grid {} variant {}: overrides: {}", path, grid.name(), name, *error));
      }
      pb::TextFormat::Printer printer;
      printer.SetSingleLineMode(true);
      printer.PrintToString(change, &merged_overrides);
      make(grid.name(), name, merged_overrides);
      std::size_t k = on.size();
      while (k-- > 0) {
        if (++pick[k] < on[k]->variant_size()) break;
        pick[k] = 0;
        if (k == 0) more = false;
      }
    }
  }
  if (study.has_replicate()) {
    const auto& rep = study.replicate();
    s.seeds = rep.has_seeds() ? rep.seeds() : 10;
    if (s.seeds < 2 || s.seeds > 1000)
      throw InputError(fmt::format("{}: replicate.seeds: {} is out of range; allowed 2 ... 1000", path, s.seeds));
    if (rep.variant_size() == 0) throw InputError(fmt::format("{}: replicate.variant: missing; name the variants to replicate", path));
    const std::size_t originals = s.variants.size();
    for (const auto& name : rep.variant()) {
      std::size_t at = originals;
      for (std::size_t i = 0; i < originals; ++i)
        if (s.variants[i].name == name) at = i;
      if (at == originals) throw InputError(fmt::format("{}: replicate.variant: no variant named '{}'", path, name));
      if (std::find(s.replicated.begin(), s.replicated.end(), name) != s.replicated.end())
        throw InputError(fmt::format("{}: replicate.variant: '{}' is named twice", path, name));
      s.replicated.push_back(name);
      const auto original = s.variants[at];  // a copy: make() grows the list
      const auto& n = original.spec.noise;
      const bool ideal = n.airspeed_m_s == 0.0 && n.ground_speed_m_s == 0.0 && n.vertical_speed_m_s == 0.0 && n.alpha_rad == 0.0;
      const unsigned draws = ideal ? 1u : rep.has_control_noise_draws() ? rep.control_noise_draws() : 16u;
      if (draws < 1 || draws > 1000)
        throw InputError(fmt::format("{}: replicate.control_noise_draws: {} is out of range; allowed 1 ... 1000", path, draws));
      for (unsigned k = 1; k <= s.seeds; ++k) {
        config::Experiment change;
        if (const auto error = apply_overrides(change, original.overrides))
          throw InputError(fmt::format("{}: replicate {}: overrides: {}", path, name, *error));
        change.mutable_sweep()->set_seed(original.spec.proto.sweep().seed() + k - 1);
        if (draws > 1) change.mutable_sweep()->set_control_noise_draws(draws);
        std::string merged_overrides;
        pb::TextFormat::Printer printer;
        printer.SetSingleLineMode(true);
        printer.PrintToString(change, &merged_overrides);
        const std::string replicate = fmt::format("{}__seed-{}", name, k);
        if (!names.insert(replicate).second)
          throw InputError(fmt::format("{}: replicate {}: the name {} is used twice", path, name, replicate));
        make("replicate", replicate, merged_overrides);
        s.variants.back().replicates = name;
        s.variants.back().replicate = k;
      }
    }
  }
  return s;
}

ReplicatedFindings replicated_findings(const std::string& variant, const std::vector<const ExperimentSpec*>& specs,
                                       const std::vector<const results::SweepResults*>& results) {
  ReplicatedFindings f;
  f.variant = variant;
  f.seeds = results.size();
  if (results.empty() || results.size() != specs.size()) return f;
  const auto& spec = *specs.front();
  const double step = spec.proto.sweep().w_eval_step_m_s();
  // Seed-to-seed spread: of the width at each alpha, and of the mean centre.
  const auto alphas = static_cast<std::size_t>(results.front()->alpha_size());
  const auto sd = [](const std::vector<double>& v) {
    double m = 0.0;
    for (double x : v) m += x;
    m /= static_cast<double>(v.size());
    double q = 0.0;
    for (double x : v) q += (x - m) * (x - m);
    return v.size() > 1 ? std::sqrt(q / static_cast<double>(v.size() - 1)) : 0.0;
  };
  double width_sd = 0.0;
  for (std::size_t a = 0; a < alphas; ++a) {
    std::vector<double> w;
    for (std::size_t k = 0; k < results.size(); ++k)
      w.push_back(headline_zone(*specs[k], results[k]->alpha(static_cast<int>(a))).width_m_s());
    width_sd += sd(w);
  }
  f.width_sd_m_s = alphas ? width_sd / static_cast<double>(alphas) : 0.0;
  std::vector<double> centres, widths;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const auto z = summarise_zones(*specs[k], *results[k]);
    centres.push_back(z.mean_centre_m_s);
    widths.push_back(z.max_width_m_s);
  }
  f.centre_sd_m_s = sd(centres);
  f.thresholds.spread_m_s = std::max(2.0 * step, 3.0 * f.width_sd_m_s);
  f.thresholds.centre_m_s = std::max(0.5 * step, 3.0 * f.centre_sd_m_s);
  std::map<double, std::size_t> widest;
  for (std::size_t k = 0; k < results.size(); ++k) {
    f.per_seed.push_back(summarise_zones(*specs[k], *results[k], f.thresholds));
    const auto& z = f.per_seed.back();
    f.width_near_paper += z.width_near_paper;
    f.varies_with_alpha += z.varies_with_alpha;
    f.asymmetric += z.asymmetric;
    ++widest[z.max_alpha_deg];
  }
  for (const auto& [alpha, count] : widest)
    if (count > f.widest_alpha_agrees) {
      f.widest_alpha_agrees = count;
      f.widest_alpha_deg = alpha;
    }
  double m = 0.0, c = 0.0;
  for (std::size_t k = 0; k < widths.size(); ++k) {
    m += widths[k];
    c += centres[k];
  }
  f.mean_max_width_m_s = m / static_cast<double>(widths.size());
  f.sd_max_width_m_s = sd(widths);
  f.mean_centre_m_s = c / static_cast<double>(centres.size());
  return f;
}

ZoneSummary summarise_zones(const ExperimentSpec& spec, const results::SweepResults& r, const ZoneThresholds& t) {
  ZoneSummary z;
  if (r.alpha_size() == 0) return z;
  z.max_width_m_s = -1.0;
  z.min_width_m_s = 1e300;
  double sum_centre = 0.0, above = 0.0, below = 0.0;
  for (const auto& a : r.alpha()) {
    const auto& zone = headline_zone(spec, a);
    if (zone.width_m_s() > z.max_width_m_s) {
      z.max_width_m_s = zone.width_m_s();
      z.max_alpha_deg = a.alpha_deg();
    }
    if (zone.width_m_s() < z.min_width_m_s) {
      z.min_width_m_s = zone.width_m_s();
      z.min_alpha_deg = a.alpha_deg();
    }
    sum_centre += zone.centre_m_s();
    above += std::max(0.0, zone.hi_m_s());
    below += std::max(0.0, -zone.lo_m_s());
  }
  const double n = static_cast<double>(r.alpha_size());
  const double step = spec.proto.sweep().w_eval_step_m_s();
  z.spread_m_s = z.max_width_m_s - z.min_width_m_s;
  z.mean_centre_m_s = sum_centre / n;
  z.mean_above_m_s = above / n;
  z.mean_below_m_s = below / n;
  z.width_near_paper = std::abs(z.max_width_m_s - 0.6) <= 0.25 * 0.6;
  const double spread = t.spread_m_s ? *t.spread_m_s : 2 * step;
  const double centre = t.centre_m_s ? *t.centre_m_s : 0.5 * step;
  z.varies_with_alpha = z.spread_m_s > spread + 1e-12;
  // (Extents above and below w = 0 that differ by more than the centre's threshold twice
  // over are the same asymmetry seen the other way.)
  z.asymmetric = !(std::abs(z.mean_centre_m_s) <= centre + 1e-12 && std::abs(above - below) / n <= 2.0 * centre);
  return z;
}

double PaperDistance::total() const { return std::sqrt(width * width + spread * spread + centre * centre); }

PaperDistance distance_to_paper(const ExperimentSpec& spec, const ZoneSummary& z) {
  const double step = spec.proto.sweep().w_eval_step_m_s();
  PaperDistance d;
  d.width = std::abs(z.max_width_m_s - 0.6) / 0.6;
  d.spread = z.varies_with_alpha ? 0.0 : std::max(0.0, 2 * step - z.spread_m_s) / (2 * step);
  d.centre = z.asymmetric ? 0.0 : std::max(0.0, 0.5 * step - std::abs(z.mean_centre_m_s)) / (0.5 * step);
  return d;
}

}  // namespace updraft::experiment
