#include "flight.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "dds/pubsub.h"
#include "dds/security.h"
#include "dds/service.h"
#include "flightlog/evaluate.h"
#include "launch.h"
#include "live.h"
#include "util/error.h"
#include "util/subprocess.h"

namespace updraft::cli {
namespace fs = std::filesystem;

detection::SinkPolar parse_polar_option(const std::string& text) {
  std::array<detection::PolarPoint, 3> points;
  std::istringstream in(text);
  std::string item;
  std::size_t n = 0;
  while (std::getline(in, item, ',')) {
    const auto colon = item.find(':');
    double kmh = 0, sink = 0;
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no colon");
      std::size_t used = 0;
      kmh = std::stod(item.substr(0, colon), &used);
      if (used != colon) throw std::invalid_argument("trailing text");
      const std::string s = item.substr(colon + 1);
      sink = std::stod(s, &used);
      if (used != s.size()) throw std::invalid_argument("trailing text");
    } catch (const std::logic_error&) {
      throw InputError(fmt::format("--polar: '{}' is not AIRSPEED_KMH:SINK_M_S", item));
    }
    if (n == 3) throw InputError(fmt::format("--polar '{}': exactly three points, AIRSPEED_KMH:SINK_M_S each", text));
    points[n++] = {kmh / 3.6, sink};
  }
  if (n != 3) throw InputError(fmt::format("--polar '{}': exactly three points, AIRSPEED_KMH:SINK_M_S each", text));
  return detection::SinkPolar::from_points(points, "--polar");
}

namespace {

const char* verdict_name(learning::Verdict v) {
  switch (v) {
    case learning::Verdict::kRising: return "rising";
    case learning::Verdict::kSinking: return "sinking";
    default: return "uncertain";
  }
}

double rising_share(const flightlog::MethodRun& m) {
  std::size_t n = 0;
  for (const auto& c : m.calls) n += c.verdict == learning::Verdict::kRising;
  return m.calls.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(m.calls.size());
}

void write_report(const flightlog::Flight& flight, const flightlog::FlightEvaluation& e, const std::string& polar_text,
                  const std::string& dir) {
  const auto& obs = e.track.observations;
  {
    std::ofstream csv(dir + "/track.csv");
    csv << "time_s,x_m,y_m,z_m,airspeed_m_s,vario_m_s,netto_m_s,circling,climb";
    for (const auto& m : e.methods) csv << ",verdict_" << m.method << ",output_" << m.method;
    csv << "\n";
    std::vector<int> climb_of(obs.size(), -1);
    for (std::size_t k = 0; k < e.climbs.size(); ++k)
      for (std::size_t i = e.climbs[k].first; i <= e.climbs[k].last; ++i) climb_of[i] = static_cast<int>(k);
    std::vector<std::size_t> next(e.methods.size(), 0);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const auto& o = obs[i];
      csv << fmt::format("{:.1f},{:.1f},{:.1f},{:.1f},{:.3f},{:.3f},{:.3f},{},{}", o.t_s, o.x_m, o.y_m, o.z_m,
                         o.m.airspeed_m_s, o.m.vertical_speed_m_s, e.netto_m_s[i], e.circling[i] ? 1 : 0, climb_of[i]);
      for (std::size_t m = 0; m < e.methods.size(); ++m) {
        const auto& r = e.methods[m];
        auto& j = next[m];
        if (j < r.calls.size() && r.calls[j].t_s == o.t_s) {
          csv << "," << static_cast<int>(r.calls[j].verdict) << "," << fmt::format("{:.4f}", r.output[j]);
          ++j;
        } else {
          csv << ",,";
        }
      }
      csv << "\n";
    }
  }
  nlohmann::json score;
  score["file"] = flight.path;
  score["fixes"] = flight.fixes.size();
  score["observations"] = obs.size();
  score["hours"] = obs.empty() ? 0.0 : (obs.back().t_s - obs.front().t_s) / 3600.0;
  score["polar_kmh_m_s"] = polar_text;
  score["notes"] = e.track.notes;
  for (const auto& c : e.climbs)
    score["climbs"].push_back({{"start_s", c.start_s}, {"end_s", c.end_s}, {"gain_m", c.gain_m}, {"rate_m_s", c.rate_m_s}});
  for (const auto& m : e.methods) {
    nlohmann::json j;
    j["id"] = m.id;
    j["missing_inputs"] = m.missing;
    j["climbs_called"] = m.score.called;
    j["median_lead_s"] = m.score.median_lead_s;
    j["rising_in_sinking_glide_per_hour"] = m.score.rising_in_sink_per_hour;
    j["rising_in_sinking_glide"] = m.score.rising_in_sink;
    j["sinking_glide_hours"] = m.score.sink_glide_hours;
    j["rising_fraction_while_climbing"] = m.score.rising_fraction_in_climbs;
    j["rising_fraction_of_calls"] = rising_share(m);
    for (const auto& c : m.score.climbs) j["lead_s"].push_back(c.called ? nlohmann::json(c.lead_s) : nlohmann::json());
    score["methods"][m.method] = j;
  }
  std::ofstream(dir + "/score.json") << score.dump(2) << "\n";

  std::ofstream md(dir + "/report.md");
  md << "# Detectors on a real flight: " << fs::path(flight.path).filename().string() << "\n\n";
  md << fmt::format("{} fixes, {:.2f} h, {:04}-{:02}-{:02}; glider type in the log: '{}'.\n\n", flight.fixes.size(),
                    score["hours"].get<double>(), flight.year, flight.month, flight.day, flight.glider_type);
  md << "There is no truth for the air in a real flight. The thermals here are the pilot's circling climbs (the "
        "track turns 180 deg or more within 30 s, for at least 60 s, gaining at least 30 m). A detector is "
        "scored by whether it says \"rising\" as each climb starts: the lead is how long before the start its "
        "\"rising\" episode that is still on began (at most 120 s back, not past the previous climb), or, negative, "
        "how long after the start it first says \"rising\", and by how often it starts saying \"rising\" in straight glides through "
        "sinking air (netto averaged over a minute below -0.3 m/s; netto needs the polar, so this reference "
        "shares the netto-based detectors' view of the air and favours them).\n\n";
  md << fmt::format("Sink polar: {} (km/h:m/s). The log names no glider type; the default is a Discus 2b at 312 kg "
                    "(XCSoar's polar store), a standard-class glider, an assumption: `--polar` sets another.\n\n",
                    polar_text);
  md << "What the log lacks:\n\n";
  for (const auto& n : e.track.notes) md << "- " << n << "\n";
  md << fmt::format("\n{} circling climbs found, {:.1f} h of straight glide in sinking air.\n\n", e.climbs.size(),
                    e.methods.empty() ? 0.0 : e.methods.front().score.sink_glide_hours);
  md << "| method | climbs called | median lead (s) | \"rising\" starts in sinking glide per hour | \"rising\" while climbing | \"rising\" of all calls | inputs missing |\n";
  md << "|---|---|---|---|---|---|---|\n";
  for (const auto& m : e.methods) {
    std::string missing;
    for (const auto& x : m.missing) missing += (missing.empty() ? "" : ", ") + x;
    md << fmt::format("| {} | {} / {} | {:+.0f} | {:.1f} | {:.0f} % | {:.0f} % | {} |\n", m.method, m.score.called,
                      e.climbs.size(), m.score.median_lead_s, m.score.rising_in_sink_per_hour,
                      100.0 * m.score.rising_fraction_in_climbs, 100.0 * rising_share(m), missing.empty() ? "none" : missing);
  }
  md << "\nThe locator's verdicts are the netto variometer's (it adds a centre estimate, which a real flight cannot "
        "check). The neuron was trained on a simulated glider with ideal sensors (the quick preset); a real glider "
        "at other speeds with the inputs it lacks set to their training mean is far outside what it learned.\n";
  md << "\nDetector parameters:\n\n";
  for (const auto& m : e.methods) md << "- " << m.method << ": " << m.id << "\n";
  md << "\nFiles: `track.csv` (every observation with each method's verdict: 0 sinking, 1 uncertain, 2 rising), "
        "`score.json`, `flight.png` (the track coloured by the netto method's calls, altitude with the climbs, "
        "each method's calls against time).\n";
}

}  // namespace

int run_flight(const FlightOptions& options) {
  const auto flight = flightlog::read_igc(options.igc);
  const auto polar = parse_polar_option(options.polar);
  const std::string dir =
      options.out_dir.empty() ? "out/flight-" + fs::path(options.igc).stem().string() : options.out_dir;
  detection::DetectorOptions base;
  std::vector<detection::Method> methods = {detection::Method::kNetto, detection::Method::kEkf,
                                            detection::Method::kLocator, detection::Method::kNeuron};
  const std::string model_path =
      options.model.empty() ? train_default_model(model_root(dir)) : options.model;
  base.model = learning::load_checkpoint(model_path);
  const auto e = flightlog::evaluate_flight(flight, polar, methods, base);
  fs::create_directories(dir);
  write_report(flight, e, options.polar, dir);
  spdlog::info("{}: {} fixes, {} circling climbs", options.igc, flight.fixes.size(), e.climbs.size());
  for (const auto& m : e.methods)
    spdlog::info("  {:8} called {} of {} climbs, median lead {:+.0f} s, {:.1f} rising starts/h in sinking glide",
                 m.method, m.score.called, e.climbs.size(), m.score.median_lead_s, m.score.rising_in_sink_per_hour);
  if (options.plots) {
    const std::string script = std::string(UPDRAFT_SOURCE_DIR) + "/scripts/plot_flight.py";
    SpawnOptions o;
    o.output = SpawnOptions::Output::kLogFile;
    o.log_file = dir + "/plot.log";
    if (Subprocess({"/usr/bin/python3", script, dir}, o).wait(std::chrono::minutes(5)) != 0) {
      spdlog::warn("the flight plot failed; see {}/plot.log", dir);
    } else {
      fs::remove(dir + "/plot.log");
    }
  }
  spdlog::info("report in {}/report.md", dir);
  return 0;
}

int run_replay(const ReplayOptions& options) {
  dds::StopSignal stop;
  const auto security = dds::security_for(options.security, "glider");
  const auto flight = flightlog::read_igc(options.igc);
  const auto track = flightlog::track_of(flight);
  std::string id = options.aircraft_id;
  if (id.empty()) id = flight.competition_id.empty() ? fs::path(options.igc).stem().string() : flight.competition_id;
  for (const auto& n : track.notes) spdlog::info("{}: {}", options.igc, n);
  dds::Participant participant(dds::resolve_domain_id(options.domain), dds::resolve_profiles_file(options.qos),
                               "updraft-replay", security ? &*security : nullptr);
  dds::Writer<msg::LiveFlightState> writer(participant);
  // Late subscribers get recent history from the live QoS; waiting a little for the first
  // lets a detector started at the same time see the flight from its start.
  if (!writer.wait_for_readers(1, std::chrono::seconds(5))) spdlog::info("no subscriber yet; replaying anyway");
  const auto start = std::chrono::steady_clock::now();
  std::size_t written = 0;
  for (std::size_t i = 0; i < track.observations.size() && !stop.stop_requested(); ++i) {
    const auto& o = track.observations[i];
    if (options.speed > 0) {
      const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(o.t_s / options.speed));
      const auto wait = due - std::chrono::steady_clock::now();
      if (wait > std::chrono::steady_clock::duration::zero() &&
          stop.wait_for(std::chrono::duration_cast<std::chrono::milliseconds>(wait)))
        break;
    }
    msg::LiveFlightState s;
    s.aircraft_id(id);
    s.time_us(static_cast<std::uint64_t>(track.utc_us[i]));
    s.x_m(o.x_m);
    s.y_m(o.y_m);
    s.z_m(o.z_m);
    s.airspeed_m_s(o.m.airspeed_m_s);
    s.horizontal_airspeed_m_s(o.m.horizontal_airspeed_m_s);
    s.ground_speed_m_s(o.m.ground_speed_m_s);
    s.vertical_speed_m_s(o.m.vertical_speed_m_s);
    s.alpha_rad(o.m.alpha_rad);
    s.lift_to_drag(o.m.lift_to_drag);
    s.glide_angle_rad(o.m.glide_angle_rad);
    s.flight_path_angle_rad(o.m.flight_path_angle_rad);
    eprosima::fastrtps::Time_t when;
    when.seconds = static_cast<std::int32_t>(track.utc_us[i] / 1000000);
    when.nanosec = static_cast<std::uint32_t>(track.utc_us[i] % 1000000) * 1000u;
    if (writer.write(s, when)) ++written;
  }
  spdlog::info("replayed {} of {} flight states of {} as aircraft {}", written, track.observations.size(), options.igc, id);
  return stop.stop_requested() ? 130 : 0;
}

}  // namespace updraft::cli
