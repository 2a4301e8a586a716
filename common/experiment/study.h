#pragma once
/// Studies of the paper's zone of uncertainty: a base experiment and axes of variants,
/// each variant a change to the base; per variant the zone's headline figures and which
/// of the paper's three findings it reproduces.

#include <optional>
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
  std::string replicates;  ///< a replicate's variant's name ("" for the variants themselves)
  unsigned replicate = 0;  ///< its number, 1 ... seeds
};

struct StudySpec {
  std::string name;
  std::string source;
  std::string base;  ///< the base experiment's file, as the study names it, relative to here
  std::vector<StudyVariantSpec> variants;  ///< the base first, then each axis's variants, then the replicates
  std::vector<std::string> replicated;     ///< the variants replicated, in the study's order
  unsigned seeds = 0;                      ///< replicates of each
};

/// `base` changed by `overrides` (a fragment of an Experiment in text format), as a study
/// variant changes its base: fields it sets replace the base's, a list it sets replaces the
/// base's list. nullopt, or the parse error ("line:column: reason").
std::optional<std::string> apply_overrides(config::Experiment& base, const std::string& overrides);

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
/// What "varies with alpha" and "asymmetric" must exceed: by default two grid steps of spread
/// and half a grid step of centre (the grid's resolution); a replicated study's are set above
/// the seed-to-seed spread (replicated_findings).
struct ZoneThresholds {
  std::optional<double> spread_m_s, centre_m_s;
};
ZoneSummary summarise_zones(const ExperimentSpec& spec, const results::SweepResults& r, const ZoneThresholds& t = {});

/// One replicated variant's findings over its seeds. The thresholds: "varies with alpha" is
/// a spread over alpha above three times the seed-to-seed standard deviation of the zone's
/// width at one alpha (the range that noise alone gives a handful of alphas), and at least
/// two grid steps; "asymmetric", a mean centre beyond three times the seed-to-seed standard
/// deviation of the mean centre, and at least half a grid step. A finding holds for the
/// variant when it holds on 8 seeds in 10 or more.
struct ReplicatedFindings {
  std::string variant;
  std::size_t seeds = 0;
  ZoneThresholds thresholds;
  double width_sd_m_s = 0.0;    ///< seed-to-seed, at one alpha (mean over the alphas)
  double centre_sd_m_s = 0.0;   ///< seed-to-seed, of the mean centre
  std::vector<ZoneSummary> per_seed;
  std::size_t width_near_paper = 0, varies_with_alpha = 0, asymmetric = 0;  ///< seeds where it holds
  std::size_t widest_alpha_agrees = 0;  ///< seeds whose widest alpha is the most common one
  double widest_alpha_deg = 0.0;        ///< that alpha
  double mean_max_width_m_s = 0.0, sd_max_width_m_s = 0.0;
  double mean_centre_m_s = 0.0;
};
ReplicatedFindings replicated_findings(const std::string& variant, const std::vector<const ExperimentSpec*>& specs,
                                       const std::vector<const results::SweepResults*>& results);
/// Holds on at least this share of the seeds.
inline constexpr double kReplicatedShare = 0.8;

/// How far a variant is from the paper's three findings, each term relative to what the
/// finding asks:
///  - width: |max width - 0.6 m/s| / 0.6 m/s (the one figure the paper gives; the finding
///    counts within 0.25 as reproduced);
///  - spread: (two grid steps - spread over alpha) / two grid steps, when below;
///  - centre: (half a grid step - |mean centre|) / half a grid step, when below (the
///    finding's other way to be asymmetric, extents differing by a step, also gives 0).
/// The paper gives a number only for the width; for the other two only that they hold.
struct PaperDistance {
  double width = 0.0, spread = 0.0, centre = 0.0;
  double total() const;  ///< the Euclidean norm of the three
};
PaperDistance distance_to_paper(const ExperimentSpec& spec, const ZoneSummary& z);

}  // namespace updraft::experiment
