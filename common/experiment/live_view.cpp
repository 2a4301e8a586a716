#include "experiment/live_view.h"

#include <algorithm>

namespace updraft::experiment {

using nlohmann::json;

bool LiveView::detailed(const std::string& id) {
  if (std::find(detailed_ids_.begin(), detailed_ids_.end(), id) != detailed_ids_.end()) return true;
  if (detailed_ids_.size() >= options_.detailed_aircraft) return false;
  detailed_ids_.push_back(id);
  return true;
}

void LiveView::on_state(const std::string& id, std::uint64_t time_us, double x_m, double y_m, double z_m) {
  auto& a = aircraft_[id];
  a.time_us = time_us;
  a.x_m = x_m;
  a.y_m = y_m;
  a.z_m = z_m;
  if (detailed(id)) {
    a.track.push_back({x_m, y_m, a.verdict ? static_cast<double>(*a.verdict) : -1.0});
    if (a.track.size() > options_.track_points) a.track.pop_front();
  }
  ++states_;
  ++version_;
}

void LiveView::on_detection(const std::string& id, std::uint64_t measured_time_us, std::uint8_t verdict, double output) {
  auto& a = aircraft_[id];
  a.verdict = verdict;
  a.output = output;
  if (detailed(id)) {
    if (!a.track.empty()) a.track.back()[2] = verdict;
    a.series.push_back({static_cast<double>(measured_time_us) / 1e6, output, a.true_w_m_s.value_or(0.0)});
    if (a.series.size() > options_.series_points) a.series.pop_front();
  }
  ++detections_;
  ++version_;
}

void LiveView::on_air(const std::string& id, std::uint64_t, double vertical_m_s) {
  aircraft_[id].true_w_m_s = vertical_m_s;
  ++version_;
}

void LiveView::on_thermals(std::uint64_t time_us, std::vector<Thermal> thermals) {
  thermals_time_us_ = time_us;
  thermals_ = std::move(thermals);
  ++version_;
}

void LiveView::on_progress(const Progress& p) {
  progress_ = p;
  ++version_;
}

void LiveView::on_service(const std::string& role, const std::string& name, const std::string& instance, bool alive) {
  auto& s = services_[instance];
  if (!role.empty()) s["role"] = role;
  if (!name.empty()) s["name"] = name;
  s["alive"] = alive;
  ++version_;
}

json LiveView::snapshot() const {
  json out;
  json aircraft = json::array();
  for (const auto& [id, a] : aircraft_) {
    aircraft.push_back({{"id", id},
                        {"t_s", static_cast<double>(a.time_us) / 1e6},
                        {"x_m", a.x_m},
                        {"y_m", a.y_m},
                        {"z_m", a.z_m},
                        {"verdict", a.verdict ? json(*a.verdict) : json(nullptr)},
                        {"output", a.output ? json(*a.output) : json(nullptr)},
                        {"true_w_m_s", a.true_w_m_s ? json(*a.true_w_m_s) : json(nullptr)}});
  }
  out["aircraft"] = std::move(aircraft);
  json tracks = json::object(), series = json::object();
  for (const auto& id : detailed_ids_) {
    const auto& a = aircraft_.at(id);
    tracks[id] = json(std::vector<std::array<double, 3>>(a.track.begin(), a.track.end()));
    series[id] = json(std::vector<std::array<double, 3>>(a.series.begin(), a.series.end()));
  }
  out["tracks"] = std::move(tracks);
  out["series"] = std::move(series);
  json thermals = json::array();
  for (const auto& t : thermals_) thermals.push_back({{"x_m", t.x_m}, {"y_m", t.y_m}, {"radius_m", t.radius_m}, {"peak_m_s", t.peak_m_s}});
  out["thermals"] = {{"t_s", static_cast<double>(thermals_time_us_) / 1e6}, {"list", std::move(thermals)}};
  if (progress_) {
    out["sweep"] = {{"sweep_id", progress_->sweep_id},     {"runs_done", progress_->runs_done},
                    {"runs_total", progress_->runs_total}, {"workers", progress_->workers},
                    {"runs_per_s", progress_->runs_per_s}, {"complete", progress_->complete},
                    {"waiting_for", progress_->waiting_for}};
  } else {
    out["sweep"] = nullptr;
  }
  json services = json::array();
  for (const auto& [instance, s] : services_) {
    json entry = s;
    entry["instance"] = instance;
    services.push_back(std::move(entry));
  }
  out["services"] = std::move(services);
  out["counts"] = {{"states", states_}, {"detections", detections_}};
  out["version"] = version_;
  return out;
}

}  // namespace updraft::experiment
