#include "simulation/flight_truth.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "util/error.h"
#include "util/text_file.h"

namespace updraft::simulation {

FlightTruth read_truth(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text_file(path, "truth file"));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: not JSON: {}", path, e.what()));
  }
  FlightTruth t;
  t.path = path;
  auto need = [&](const nlohmann::json& parent, const char* key, const char* where) -> const nlohmann::json& {
    if (!parent.is_object() || !parent.contains(key)) throw InputError(fmt::format("{}: {}{}: missing", path, where, key));
    return parent[key];
  };
  try {
    t.interval_s = need(j, "interval_s", "").get<double>();
    t.tas = need(j, "tas", "").get<bool>();
    t.glider_type = need(j, "glider_type", "").get<std::string>();
    const auto& fixes = need(j, "fixes", "");
    t.t_s = need(fixes, "t_s", "fixes.").get<std::vector<double>>();
    t.w_m_s = need(fixes, "w_m_s", "fixes.").get<std::vector<double>>();
    t.z_m = need(fixes, "z_m", "fixes.").get<std::vector<double>>();
    t.circling = need(fixes, "circling", "fixes.").get<std::vector<bool>>();
    if (j.contains("wind")) t.wind_m_s = std::array<double, 2>{need(j["wind"], "east_m_s", "wind.").get<double>(),
                                                               need(j["wind"], "north_m_s", "wind.").get<double>()};
    if (j.contains("polar")) {
      const auto& p = j["polar"];
      t.polar = std::array<double, 3>{need(p, "a_s_m", "polar.").get<double>(), need(p, "b", "polar.").get<double>(),
                                      need(p, "c_m_s", "polar.").get<double>()};
      t.cruise_m_s = need(p, "cruise_m_s", "polar.").get<double>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: a field of the wrong type: {}", path, e.what()));
  }
  const std::size_t n = t.t_s.size();
  if (t.w_m_s.size() != n || t.z_m.size() != n || t.circling.size() != n)
    throw InputError(fmt::format("{}: fixes: t_s, w_m_s, z_m and circling must have one entry per fix ({}, {}, {}, {})",
                                 path, n, t.w_m_s.size(), t.z_m.size(), t.circling.size()));
  for (std::size_t i = 1; i < n; ++i)
    if (!(t.t_s[i] > t.t_s[i - 1])) throw InputError(fmt::format("{}: fixes.t_s[{}]: time does not increase", path, i));
  return t;
}

FlightScore score_against_truth(const FlightTruth& truth, const std::vector<flightlog::CallAt>& calls,
                                const ScoringOptions& options) {
  std::vector<TruthSample> samples;
  samples.reserve(truth.t_s.size());
  for (std::size_t i = 0; i < truth.t_s.size(); ++i) samples.push_back({truth.t_s[i], truth.w_m_s[i]});
  std::vector<DetectionSample> detections;
  detections.reserve(calls.size());
  for (const auto& c : calls) detections.push_back({c.t_s, c.verdict});
  return score_flight(samples, detections, options);
}

ClimbMatch match_climbs(const FlightTruth& truth, const std::vector<flightlog::Climb>& found,
                        const flightlog::ClimbOptions& options) {
  struct Span {
    double from_s, to_s;
  };
  std::vector<Span> circled;
  for (std::size_t i = 0; i < truth.t_s.size();) {
    if (!truth.circling[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < truth.t_s.size() && truth.circling[j + 1]) ++j;
    if (truth.t_s[j] - truth.t_s[i] >= options.min_duration_s && truth.z_m[j] - truth.z_m[i] >= options.min_gain_m)
      circled.push_back({truth.t_s[i], truth.t_s[j]});
    i = j + 1;
  }
  auto overlaps = [](const Span& a, double from_s, double to_s) { return a.from_s <= to_s && from_s <= a.to_s; };
  ClimbMatch m;
  m.circled = circled.size();
  for (const auto& c : circled) {
    for (const auto& f : found)
      if (overlaps(c, f.start_s, f.end_s)) {
        ++m.found;
        break;
      }
  }
  for (const auto& f : found) {
    bool any = false;
    for (const auto& c : circled) any = any || overlaps(c, f.start_s, f.end_s);
    if (!any) ++m.spurious;
  }
  return m;
}

}  // namespace updraft::simulation
