#pragma once
/// Statistics over the R repeated runs, shared by the in-process sweep and the farm
/// coordinator so that both write the same numbers.

#include <string>
#include <vector>

#include "experiment/config.h"
#include "results.pb.h"

namespace updraft::experiment {

constexpr std::uint32_t kResultsFormatVersion = 1;

/// Still-air glide at one aircraft angle of attack.
results::GlidePoint glide_point(const ExperimentSpec& spec, double alpha_rad);

/// Per (alpha, w): delta statistics and misclassification rate; per alpha: both zones.
/// `outputs_by_run[r][j]` is run r's output at spec.w_eval_m_s[j].
results::AlphaResult aggregate_alpha(const ExperimentSpec& spec, std::size_t alpha_index,
                                     const std::vector<std::vector<double>>& outputs_by_run);

/// The zone the experiment's zone_definition names (sweep.zone_definition), of one alpha.
const results::Zone& headline_zone(const ExperimentSpec& spec, const results::AlphaResult& a);
/// That definition in words, for reports.
std::string zone_definition_text(const ExperimentSpec& spec);

/// Width of one run's own zone (|y - t| > tolerance hull), in m/s.
double run_zone_width_m_s(const ExperimentSpec& spec, const std::vector<double>& outputs);

/// The whole results message: experiment, per-alpha results and the aircraft's polar.
results::SweepResults assemble_results(const ExperimentSpec& spec, std::vector<results::AlphaResult> per_alpha);

}  // namespace updraft::experiment
