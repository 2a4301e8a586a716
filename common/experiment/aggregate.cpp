#include "experiment/aggregate.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "learning/metrics.h"
#include "physics/glide.h"
#include "util/units.h"

namespace updraft::experiment {
namespace {

void fill_zone(const learning::ZoneInterval& z, results::Zone* out) {
  out->set_found(z.found);
  out->set_lo_m_s(z.lo_m_s);
  out->set_hi_m_s(z.hi_m_s);
  out->set_width_m_s(z.width_m_s());
  out->set_centre_m_s(z.centre_m_s());
}

}  // namespace

results::GlidePoint glide_point(const ExperimentSpec& spec, double alpha_rad) {
  const auto s = physics::steady_glide(spec.aircraft, alpha_rad, {0.0, 0.0}, spec.proto.air().altitude_m());
  results::GlidePoint p;
  p.set_alpha_deg(rad_to_deg(alpha_rad));
  p.set_lift_coefficient(s.lift_coefficient);
  p.set_drag_coefficient(s.drag_coefficient);
  p.set_lift_to_drag(s.lift_to_drag);
  p.set_glide_angle_deg(rad_to_deg(s.glide_angle_rad));
  p.set_airspeed_m_s(s.airspeed_m_s);
  p.set_horizontal_airspeed_m_s(s.horizontal_airspeed_m_s);
  p.set_sink_rate_m_s(s.sink_rate_m_s);
  p.set_reynolds_number(s.reynolds_number);
  return p;
}

results::AlphaResult aggregate_alpha(const ExperimentSpec& spec, std::size_t alpha_index,
                                     const std::vector<std::vector<double>>& outputs_by_run) {
  const auto& w_grid = spec.w_eval_m_s;
  const double tolerance = spec.proto.sweep().certainty_tolerance();
  const double threshold = spec.proto.sweep().misclassification_threshold();
  results::AlphaResult r;
  r.set_alpha_deg(spec.alpha_deg.at(alpha_index));
  *r.mutable_glide() = glide_point(spec, spec.alpha_rad(alpha_index));
  r.set_runs(static_cast<std::uint32_t>(outputs_by_run.size()));
  std::vector<bool> uncertain(w_grid.size());
  std::vector<bool> misclassified_often(w_grid.size());
  std::vector<bool> mean_uncertain(w_grid.size());
  std::vector<bool> band_uncertain(w_grid.size());
  std::vector<double> delta(outputs_by_run.size());
  std::vector<double> outputs(outputs_by_run.size());
  for (std::size_t j = 0; j < w_grid.size(); ++j) {
    const double t = learning::target_for(w_grid[j]);
    double sum = 0.0, sum_y = 0.0;
    std::size_t wrong = 0;
    for (std::size_t k = 0; k < outputs_by_run.size(); ++k) {
      const double y = outputs_by_run[k].at(j);
      outputs[k] = y;
      sum_y += y;
      delta[k] = learning::relative_error_pct(y, t);
      sum += delta[k];
      wrong += learning::misclassified(y, t) ? 1 : 0;
    }
    const double n = static_cast<double>(delta.size());
    const double mean = sum / n;
    double sq = 0.0;
    for (double d : delta) sq += (d - mean) * (d - mean);
    std::sort(delta.begin(), delta.end());
    std::sort(outputs.begin(), outputs.end());
    auto* m = r.add_margin();
    m->set_w_m_s(w_grid[j]);
    m->set_delta_mean_pct(mean);
    m->set_delta_std_pct(delta.size() > 1 ? std::sqrt(sq / (n - 1.0)) : 0.0);
    m->set_delta_p5_pct(learning::percentile_sorted(delta, 5));
    m->set_delta_p25_pct(learning::percentile_sorted(delta, 25));
    m->set_delta_p50_pct(learning::percentile_sorted(delta, 50));
    m->set_delta_p75_pct(learning::percentile_sorted(delta, 75));
    m->set_delta_p95_pct(learning::percentile_sorted(delta, 95));
    m->set_misclassification_rate(static_cast<double>(wrong) / n);
    const double median_y = learning::percentile_sorted(outputs, 50);
    m->set_output_median(median_y);
    uncertain[j] = std::abs(median_y - t) > tolerance;
    misclassified_often[j] = m->misclassification_rate() > threshold;
    mean_uncertain[j] = std::abs(sum_y / n - t) > tolerance;
    band_uncertain[j] = std::abs(learning::percentile_sorted(outputs, 5) - t) > tolerance ||
                        std::abs(learning::percentile_sorted(outputs, 95) - t) > tolerance;
  }
  fill_zone(learning::zone_hull(w_grid, uncertain), r.mutable_zone_median());
  fill_zone(learning::zone_hull(w_grid, misclassified_often), r.mutable_zone_misclassified());
  fill_zone(learning::zone_hull(w_grid, mean_uncertain), r.mutable_zone_mean());
  fill_zone(learning::zone_hull(w_grid, band_uncertain), r.mutable_zone_band());
  return r;
}

const results::Zone& headline_zone(const ExperimentSpec& spec, const results::AlphaResult& a) {
  switch (spec.proto.sweep().zone_definition()) {
    case config::Sweep::MEAN_UNCERTAIN: return a.zone_mean();
    case config::Sweep::BAND_UNCERTAIN: return a.zone_band();
    case config::Sweep::MISCLASSIFIED: return a.zone_misclassified();
    default: return a.zone_median();
  }
}

std::string zone_definition_text(const ExperimentSpec& spec) {
  const double tol = spec.proto.sweep().certainty_tolerance();
  switch (spec.proto.sweep().zone_definition()) {
    case config::Sweep::MEAN_UNCERTAIN: return fmt::format("the mean output over the runs is not within {} of its target", tol);
    case config::Sweep::BAND_UNCERTAIN:
      return fmt::format("the 5th or 95th percentile of the outputs over the runs is not within {} of its target", tol);
    case config::Sweep::MISCLASSIFIED:
      return fmt::format("more than {} % of the runs give the wrong sign", 100 * spec.proto.sweep().misclassification_threshold());
    default: return fmt::format("the median output over the runs is not within {} of its target", tol);
  }
}

double run_zone_width_m_s(const ExperimentSpec& spec, const std::vector<double>& outputs) {
  const double tolerance = spec.proto.sweep().certainty_tolerance();
  std::vector<bool> flagged(outputs.size());
  for (std::size_t j = 0; j < outputs.size(); ++j) {
    flagged[j] = std::abs(outputs[j] - learning::target_for(spec.w_eval_m_s[j])) > tolerance;
  }
  return learning::zone_hull(spec.w_eval_m_s, flagged).width_m_s();
}

results::SweepResults assemble_results(const ExperimentSpec& spec, std::vector<results::AlphaResult> per_alpha) {
  results::SweepResults out;
  out.set_format_version(kResultsFormatVersion);
  *out.mutable_experiment() = spec.proto;
  for (auto& a : per_alpha) *out.add_alpha() = std::move(a);
  // The still-air polar over the whole usable range, on a 0.1 deg grid, where a steady
  // glide exists (CL > 0).
  const double lo_deg = std::ceil(rad_to_deg(spec.aircraft.min_alpha_rad()) * 10.0) / 10.0;
  const double hi_deg = std::floor(rad_to_deg(spec.aircraft.max_alpha_rad()) * 10.0) / 10.0;
  for (long i = 0; lo_deg + 0.1 * static_cast<double>(i) <= hi_deg + 1e-9; ++i) {
    const double a_rad = deg_to_rad(std::round((lo_deg + 0.1 * static_cast<double>(i)) * 10.0) / 10.0);
    if (!spec.aircraft.covers(a_rad) || !(spec.aircraft.lift_coefficient(a_rad) > 0.0)) continue;
    *out.add_polar() = glide_point(spec, a_rad);
  }
  return out;
}

}  // namespace updraft::experiment
