#include "learning/metrics.h"

#include <cmath>
#include <stdexcept>

namespace updraft::learning {

double percentile_sorted(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) throw std::invalid_argument("percentile of no values");
  const double pos = p / 100.0 * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double frac = pos - static_cast<double>(lo);
  return sorted[lo] + frac * (sorted[hi] - sorted[lo]);
}

ZoneInterval zone_hull(const std::vector<double>& w_grid, const std::vector<bool>& flagged) {
  if (w_grid.size() != flagged.size()) throw std::invalid_argument("zone_hull: sizes differ");
  ZoneInterval zone;
  const double half_step = w_grid.size() > 1 ? 0.5 * (w_grid[1] - w_grid[0]) : 0.0;
  for (std::size_t i = 0; i < w_grid.size(); ++i) {
    if (!flagged[i]) continue;
    if (!zone.found) {
      zone.found = true;
      zone.lo_m_s = w_grid[i] - half_step;
    }
    zone.hi_m_s = w_grid[i] + half_step;
  }
  return zone;
}

}  // namespace updraft::learning
