#include "echo.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdio>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "util/error.h"

namespace updraft::cli {
namespace {

using nlohmann::json;

json to_json(const msg::ThermalDetection& d) {
  static const char* const kVerdicts[] = {"sinking", "uncertain", "rising"};
  return {{"aircraft_id", d.aircraft_id()}, {"time_us", d.time_us()}, {"measured_time_us", d.measured_time_us()},
          {"verdict", d.verdict() < 3 ? kVerdicts[d.verdict()] : "invalid"}, {"output", d.output()},
          {"confidence", d.confidence()}, {"model_id", d.model_id()}};
}
json to_json(const msg::LiveFlightState& s) {
  return {{"aircraft_id", s.aircraft_id()}, {"time_us", s.time_us()}, {"x_m", s.x_m()}, {"y_m", s.y_m()},
          {"z_m", s.z_m()}, {"airspeed_m_s", s.airspeed_m_s()}, {"horizontal_airspeed_m_s", s.horizontal_airspeed_m_s()},
          {"ground_speed_m_s", s.ground_speed_m_s()}, {"vertical_speed_m_s", s.vertical_speed_m_s()},
          {"alpha_rad", s.alpha_rad()}, {"lift_to_drag", s.lift_to_drag()}, {"glide_angle_rad", s.glide_angle_rad()},
          {"flight_path_angle_rad", s.flight_path_angle_rad()}};
}
json to_json(const msg::SweepProgress& p) {
  return {{"sweep_id", p.sweep_id()},     {"farm_id", p.farm_id()},         {"runs_done", p.runs_done()},
          {"runs_total", p.runs_total()}, {"workers_alive", p.workers_alive()}, {"runs_per_s", p.runs_per_s()},
          {"complete", p.complete()},     {"output_dir", p.output_dir()}};
}
json to_json(const msg::WorkerStatus& w) {
  return {{"worker_id", w.worker_id()}, {"host", w.host()}, {"pid", w.pid()}, {"sweep_id", w.sweep_id()},
          {"runs_done", w.runs_done()}};
}
json to_json(const msg::RunResult& r) {
  return {{"sweep_id", r.sweep_id()}, {"worker_id", r.worker_id()}, {"alpha_index", r.alpha_index()},
          {"run_index", r.run_index()}, {"outputs", r.outputs()}};
}
json to_json(const msg::WorkOrder& o) {
  json runs = json::array();
  for (const auto& r : o.runs()) runs.push_back({{"alpha_index", r.alpha_index()}, {"run_index", r.run_index()}});
  return {{"sweep_id", o.sweep_id()}, {"farm_id", o.farm_id()}, {"worker_id", o.worker_id()},
          {"order_id", o.order_id()}, {"runs", runs}};
}
json to_json(const msg::DatasetRequest& r) {
  return {{"sweep_id", r.sweep_id()},   {"requester", r.requester()}, {"request_id", r.request_id()},
          {"alpha_index", r.alpha_index()}, {"run_index", r.run_index()}, {"dataset", r.dataset()}};
}
json to_json(const msg::AirBatch& b) {
  return {{"sweep_id", b.sweep_id()},       {"requester", b.requester()},   {"request_id", b.request_id()},
          {"alpha_index", b.alpha_index()}, {"run_index", b.run_index()},   {"dataset", b.dataset()},
          {"vertical_air_m_s", b.vertical_air_m_s()}, {"horizontal_air_m_s", b.horizontal_air_m_s()}};
}
json to_json(const msg::FlightStateBatch& b) {
  return {{"sweep_id", b.sweep_id()},       {"requester", b.requester()},     {"request_id", b.request_id()},
          {"alpha_index", b.alpha_index()}, {"run_index", b.run_index()},     {"dataset", b.dataset()},
          {"window", b.window()},           {"airspeed_m_s", b.airspeed_m_s()},
          {"horizontal_airspeed_m_s", b.horizontal_airspeed_m_s()}, {"ground_speed_m_s", b.ground_speed_m_s()},
          {"vertical_speed_m_s", b.vertical_speed_m_s()}, {"alpha_rad", b.alpha_rad()},
          {"lift_to_drag", b.lift_to_drag()}, {"glide_angle_rad", b.glide_angle_rad()},
          {"flight_path_angle_rad", b.flight_path_angle_rad()}};
}

/// Reads topic T and prints its samples until `count` or a stop.
template <class T>
int echo_topic(dds::Participant& participant, const EchoOptions& options, dds::StopSignal& stop,
               std::vector<std::string> partitions = {}) {
  std::atomic<long> printed{0};
  std::optional<dds::TopicNaming> naming;
  if (options.ros_naming) naming = dds::ros_naming(dds::Topic<T>::kName, typename dds::Topic<T>::PubSubType().getName());
  dds::Reader<T> reader(
      participant,
      [&](const T& sample, const auto&) {
        if (options.count >= 0 && printed.load() >= options.count) return;
        std::fputs((to_json(sample).dump() + "\n").c_str(), stdout);
        std::fflush(stdout);
        if (++printed == options.count) stop.request_stop();
      },
      partitions, {}, dds::Topic<T>::kProfile, naming);
  bool announced = false;
  while (!stop.wait_for(std::chrono::milliseconds(100))) {
    if (!announced && reader.matched() > 0) {
      announced = true;
      spdlog::info("echo {}: matched {} writer(s)", naming ? naming->topic : dds::Topic<T>::kName, reader.matched());
    }
  }
  return 0;
}

using Echoer = std::function<int(dds::Participant&, const EchoOptions&, dds::StopSignal&)>;

const std::map<std::string, Echoer>& echoers() {
  static const std::map<std::string, Echoer> table{
      {"detections", [](auto& p, auto& o, auto& s) { return echo_topic<msg::ThermalDetection>(p, o, s); }},
      {"live_flight_states", [](auto& p, auto& o, auto& s) { return echo_topic<msg::LiveFlightState>(p, o, s); }},
      {"sweep_progress", [](auto& p, auto& o, auto& s) { return echo_topic<msg::SweepProgress>(p, o, s); }},
      {"workers", [](auto& p, auto& o, auto& s) { return echo_topic<msg::WorkerStatus>(p, o, s); }},
      {"run_results", [](auto& p, auto& o, auto& s) { return echo_topic<msg::RunResult>(p, o, s); }},
      {"work_orders", [](auto& p, auto& o, auto& s) { return echo_topic<msg::WorkOrder>(p, o, s); }},
      {"dataset_requests", [](auto& p, auto& o, auto& s) { return echo_topic<msg::DatasetRequest>(p, o, s); }},
      {"air_samples", [](auto& p, auto& o, auto& s) { return echo_topic<msg::AirBatch>(p, o, s); }},
      // Flight-state batches go to each worker's partition: read them all.
      {"flight_states", [](auto& p, auto& o, auto& s) { return echo_topic<msg::FlightStateBatch>(p, o, s, {"*"}); }},
  };
  return table;
}

}  // namespace

std::string echo_topics() {
  std::string names;
  for (const auto& [name, fn] : echoers()) names += (names.empty() ? "" : ", ") + name;
  return names;
}

int echo(const EchoOptions& options) {
  const auto it = echoers().find(options.topic);
  if (it == echoers().end()) {
    throw InputError(fmt::format("echo: unknown topic '{}'; known: {}", options.topic, echo_topics()));
  }
  dds::StopSignal stop;
  dds::Participant participant(dds::resolve_domain_id(options.domain), dds::resolve_profiles_file(options.qos),
                               "updraft-echo");
  return it->second(participant, options, stop);
}

}  // namespace updraft::cli
