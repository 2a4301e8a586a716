#include "report/live_report.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "util/error.h"

namespace updraft::report {
namespace fs = std::filesystem;

namespace {

/// One row per detection, beside the truth at its time.
void write_track_csv(const LiveTrack& t, const fs::path& path) {
  std::ofstream csv(path);
  csv << "time_s,true_w_m_s,output,verdict\n";
  std::size_t j = 0;
  for (std::size_t k = 0; k < t.detections.size(); ++k) {
    const double ts = t.detections[k].t_s;
    while (j + 1 < t.truth.size() && t.truth[j + 1].t_s <= ts) ++j;
    csv << fmt::format("{},{},{},{}\n", ts, t.truth.empty() ? 0.0 : t.truth[j].vertical_m_s, t.outputs[k],
                       static_cast<int>(t.detections[k].verdict));
  }
  if (!csv) throw InputError(path.string() + ": cannot write");
}

nlohmann::json aircraft_json(const LiveTrack& t, const simulation::FlightScore& score) {
  nlohmann::json encounters = nlohmann::json::array();
  for (const auto& e : score.encounters) {
    encounters.push_back({{"enter_s", e.enter_s}, {"exit_s", e.exit_s}, {"detected", e.detected}, {"delay_s", e.delay_s}});
  }
  return {{"steps", t.truth.size()},
          {"detections", t.detections.size()},
          {"encounters", encounters},
          {"missed_thermals", score.missed},
          {"false_alarms", score.false_alarms},
          {"flight_hours", score.flight_hours},
          {"false_alarms_per_hour", score.false_alarms_per_hour},
          {"mean_delay_s", score.mean_delay_s},
          {"max_delay_s", score.max_delay_s}};
}

}  // namespace

void write_live_report(const LiveRun& run, std::map<std::string, LiveTrack>& tracks, const DurationHistogram& latency,
                       const std::string& dir) {
  fs::create_directories(dir);
  nlohmann::json report;
  report["experiment"] = run.experiment;
  report["method"] = run.method;
  report["model_id"] = run.model_id ? nlohmann::json(*run.model_id) : nlohmann::json();
  report["alpha_deg"] = run.alpha_deg ? nlohmann::json(*run.alpha_deg) : nlohmann::json();
  report["core_threshold_m_s"] = run.core_threshold_m_s;
  report["gliders"] = run.gliders;
  report["latency_s"] = {{"detections", latency.count()},
                         {"p50", latency.quantile_s(0.5)},
                         {"p99", latency.quantile_s(0.99)},
                         {"max", latency.max_s()}};
  spdlog::info("live: {} detections; latency from flight state to detection p50 {:.1f} ms, p99 {:.1f} ms, worst {:.1f} ms",
               latency.count(), 1e3 * latency.quantile_s(0.5), 1e3 * latency.quantile_s(0.99), 1e3 * latency.max_s());
  std::size_t all_encounters = 0, all_missed = 0, all_false_alarms = 0;
  for (auto& [id, t] : tracks) {
    std::sort(t.truth.begin(), t.truth.end(), [](auto& a, auto& b) { return a.t_s < b.t_s; });
    const auto score = simulation::score_flight(t.truth, t.detections, {run.core_threshold_m_s});
    report["aircraft"][id] = aircraft_json(t, score);
    write_track_csv(t, fs::path(dir) / fmt::format("flight_{}.csv", id));
    all_encounters += score.encounters.size();
    all_missed += score.missed;
    all_false_alarms += score.false_alarms;
    if (tracks.size() <= 16) {
      spdlog::info("{}: {} encounters, {} missed, {} false alarms ({:.1f} per hour), mean delay {:.1f} s", id,
                   score.encounters.size(), score.missed, score.false_alarms, score.false_alarms_per_hour,
                   score.mean_delay_s);
    }
  }
  if (tracks.size() > 16) {
    spdlog::info("{} aircraft: {} encounters, {} missed, {} false alarms (each aircraft in score.json)", tracks.size(),
                 all_encounters, all_missed, all_false_alarms);
  }
  std::ofstream(fs::path(dir) / "score.json") << report.dump(2) << "\n";
}

}  // namespace updraft::report
