#include "flightlog/polar_fit.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "util/error.h"
#include "util/median.h"
#include "util/units.h"

namespace updraft::flightlog {

namespace {


struct Bin {
  double airspeed_m_s, sink_m_s;
  std::size_t n;
};

}  // namespace

PolarFit fit_polar(const std::vector<GlideSample>& samples, const detection::ClassProfile& prior,
                   const PolarFitOptions& options) {
  PolarFit fit{false, prior.polar(), 0, 0.0, 0.0, 0.0, 0.0, ""};
  const std::string class_name = detection::aircraft_class_name(prior.aircraft_class);
  std::map<long, std::pair<std::vector<double>, std::vector<double>>> by_bin;
  for (const auto& s : samples) {
    if (!std::isfinite(s.airspeed_m_s) || !std::isfinite(s.sink_m_s)) continue;
    if (s.airspeed_m_s < prior.min_airspeed_m_s || s.airspeed_m_s > prior.max_airspeed_m_s) continue;
    auto& b = by_bin[std::lround(std::floor(s.airspeed_m_s / options.bin_m_s))];
    b.first.push_back(s.airspeed_m_s);
    b.second.push_back(s.sink_m_s);
    ++fit.samples;
  }
  std::vector<Bin> bins;
  for (const auto& [key, b] : by_bin)
    if (b.first.size() >= options.min_bin_samples) bins.push_back({median(b.first), median(b.second), b.first.size()});
  if (fit.samples < options.min_samples || bins.empty()) {
    fit.note = fmt::format("the {} polar {} (km/h:m/s): {} glide samples at its speeds, fewer than the {} an estimate needs",
                           class_name, prior.polar_text(), fit.samples, options.min_samples);
    return fit;
  }
  fit.min_airspeed_m_s = bins.front().airspeed_m_s;
  fit.max_airspeed_m_s = bins.back().airspeed_m_s;
  // The class's polar moved up or down to the glides, its shape the class's: the offset is
  // the weighted mean of the bins' medians less the class's sink there (each median's variance
  // pi/2 sigma^2 / n). No tilt: pilots fly faster in sinking air, so a slope fitted to the
  // glides is the air's as much as the wing's.
  const auto prior_polar = prior.polar();
  double sum_w = 0.0, sum_wd = 0.0, sum_v = 0.0;
  for (const auto& b : bins) {
    const double weight = static_cast<double>(b.n);
    sum_w += weight;
    sum_wd += weight * (b.sink_m_s - prior_polar.sink_m_s(b.airspeed_m_s));
    sum_v += weight * b.airspeed_m_s;
  }
  const double v_c = sum_v / sum_w;
  fit.offset_m_s = sum_wd / sum_w;
  fit.offset_sd_m_s = std::sqrt(M_PI / 2.0) * options.sample_spread_m_s / std::sqrt(sum_w);
  // Wings of a class differ by a few tenths of a metre per second; glides that sank much more
  // or less than that flew through sinking or rising air (a ridge, a convergence), which is
  // what netto should show, so the rest is left to the air.
  std::string clamped;
  if (std::abs(fit.offset_m_s) > options.max_offset_m_s) {
    clamped = fmt::format("; the glides sank {:.2f} m/s {} than the class's polar, more than wings of a class differ "
                          "(+-{:.2f} m/s): the rest is taken to be the air's", std::abs(fit.offset_m_s),
                          fit.offset_m_s > 0 ? "more" : "less", options.max_offset_m_s);
    fit.offset_m_s = std::copysign(options.max_offset_m_s, fit.offset_m_s);
  }
  const auto at = [&](double v) { return prior_polar.sink_m_s(v) + fit.offset_m_s; };
  const double lo = prior.polar_points.front().airspeed_m_s, hi = prior.polar_points.back().airspeed_m_s;
  try {
    fit.polar = detection::SinkPolar::from_points({{{lo, at(lo)}, {0.5 * (lo + hi), at(0.5 * (lo + hi))}, {hi, at(hi)}}},
                                                  "the polar from the glides");
    fit.estimated = true;
  } catch (const InputError& e) {
    fit.note = fmt::format("the {} polar {} (km/h:m/s): the glides' polar is not physical ({})", class_name,
                           prior.polar_text(), e.what());
    return fit;
  }
  const double v_trim = prior.polar_points[1].airspeed_m_s;
  fit.note = fmt::format("estimated from {} glide samples at {:.0f}-{:.0f} km/h (their middle {:.0f} km/h): the {} polar "
                         "moved {:+.2f} m/s (+-{:.2f}), {:.2f} m/s of sink at {:.0f} km/h (the class's {:.2f})",
                         fit.samples, m_s_to_kmh(fit.min_airspeed_m_s), m_s_to_kmh(fit.max_airspeed_m_s), m_s_to_kmh(v_c),
                         class_name, fit.offset_m_s, fit.offset_sd_m_s, fit.polar.sink_m_s(v_trim), m_s_to_kmh(v_trim),
                         prior_polar.sink_m_s(v_trim)) + clamped;
  return fit;
}

}  // namespace updraft::flightlog
