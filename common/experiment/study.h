#pragma once
/// Studies of the paper's zone of uncertainty: a base experiment and axes of variants,
/// each variant a change to the base; per variant the zone's headline figures and which
/// of the paper's three findings it reproduces.

#include <string>
#include <vector>

#include "experiment/config.h"
#include "results.pb.h"

namespace updraft::experiment {

struct StudyVariantSpec {
  std::string axis;      ///< "" for the base
  std::string name;      ///< "base" for the base
  std::string overrides; ///< text format, as written
  ExperimentSpec spec;   ///< base + overrides, validated
};

struct StudySpec {
  std::string name;
  std::string source;
  std::vector<StudyVariantSpec> variants;  ///< the base first, then each axis's variants
};

/// Reads a study file. Throws InputError naming the file and the variant for a bad field,
/// an unknown base, a duplicate or malformed variant name, or overrides that do not parse
/// or make an invalid experiment (the experiment's own message, prefixed by the variant).
StudySpec load_study(const std::string& path);

/// The paper's three findings, measured on one sweep's results.
struct ZoneSummary {
  double max_width_m_s = 0.0, max_alpha_deg = 0.0;
  double min_width_m_s = 0.0, min_alpha_deg = 0.0;
  double spread_m_s = 0.0;       ///< max - min over alpha
  double mean_centre_m_s = 0.0;  ///< zone centre averaged over alpha
  double mean_above_m_s = 0.0, mean_below_m_s = 0.0;  ///< extent above and below w = 0
  bool width_near_paper = false; ///< max width within 25 % of the paper's 0.6 m/s
  bool varies_with_alpha = false;///< spread above two grid steps
  bool asymmetric = false;       ///< centre beyond half a grid step, or extents differ by a step
};
ZoneSummary summarise_zones(const ExperimentSpec& spec, const results::SweepResults& r);

}  // namespace updraft::experiment
