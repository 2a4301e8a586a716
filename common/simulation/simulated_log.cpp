#include "simulation/simulated_log.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

#include "flightlog/igc.h"
#include "flightlog/igc_writer.h"
#include "physics/geo.h"
#include "util/rng.h"
#include "util/units.h"

namespace updraft::simulation {

namespace {


/// A slowly varying error: a first-order Gauss-Markov process of stationary sd `sd`.
class SlowError {
 public:
  SlowError(double sd, double tau_s, std::uint64_t seed) : sd_(sd), tau_s_(tau_s), rng_(seed) { x_ = sd * rng_.normal(); }
  double next(double dt_s) {
    const double a = std::exp(-dt_s / tau_s_);
    x_ = a * x_ + sd_ * std::sqrt(1.0 - a * a) * rng_.normal();
    return x_;
  }

 private:
  double sd_, tau_s_;
  Rng rng_;
  double x_ = 0.0;
};

}  // namespace

std::string truth_path_of(const std::string& igc_path) {
  std::filesystem::path p(igc_path);
  p.replace_extension(".truth.json");
  return p.string();
}

flightlog::Flight record_igc(const SimulatedFlight& f, const LoggerOptions& o, std::uint64_t seed) {
  flightlog::Flight log;
  log.year = o.year;
  log.month = o.month;
  log.day = o.day;
  log.glider_type = f.type.name;
  log.competition_id = f.competition_id;
  log.extensions = flightlog::lx_extensions(o.tas);
  SlowError gnss(o.gnss_altitude_sd_m, 30.0, derive_seed(seed, name_key("gnss altitude")));
  SlowError baro(o.pressure_altitude_sd_m, 10.0, derive_seed(seed, name_key("pressure altitude")));
  Rng noise(derive_seed(seed, name_key("logger")));
  const double swing_phase = o.swing_m_s > 0.0 ? Rng(derive_seed(seed, name_key("swing"))).uniform(0.0, 2.0 * M_PI) : 0.0;
  const physics::LocalFrame frame{o.origin_latitude_deg, o.origin_longitude_deg};
  const auto every = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(o.interval_s / f.step_s)));
  const std::int64_t day0_us = (flightlog::days_from_civil(o.year, o.month, o.day) * 86400LL + o.start_hour_utc * 3600LL) * 1000000LL;
  double vario = f.steps.empty() ? 0.0 : f.steps.front().climb_m_s;
  double last_t = 0.0;
  for (std::size_t k = 0; k < f.steps.size(); ++k) {
    const auto& s = f.steps[k];
    // The vario's lag runs at the simulation's step; the logger samples it at the fixes.
    vario += f.step_s / (o.vario_tau_s + f.step_s) * (s.climb_m_s - vario);
    if (k % every != 0) continue;
    const double dt = k == 0 ? o.interval_s : s.t_s - last_t;
    last_t = s.t_s;
    flightlog::Fix x;
    x.utc_us = day0_us + static_cast<std::int64_t>(std::llround(s.t_s)) * 1000000LL;
    x.latitude_deg = flightlog::as_recorded_deg(frame.latitude_deg(s.y_m));
    x.longitude_deg = flightlog::as_recorded_deg(frame.longitude_deg(s.x_m));
    x.valid_3d = true;
    const double swing_m =
        o.swing_m_s > 0.0 ? o.swing_m_s * o.swing_period_s / (2.0 * M_PI) * std::sin(2.0 * M_PI * s.t_s / o.swing_period_s + swing_phase)
                          : 0.0;
    x.pressure_altitude_m = std::round(s.z_m + swing_m + baro.next(dt));
    x.gnss_altitude_m = std::round(s.z_m + swing_m + gnss.next(dt));
    x.extensions["FXA"] = 5;
    if (o.tas) {
      const double tas_kmh = 3.6 * (s.airspeed_m_s + o.airspeed_sd_m_s * noise.normal());
      const double gs_kmh = 3.6 * std::hypot(s.ground_east_m_s, s.ground_north_m_s);
      double track_deg = rad_to_deg(std::atan2(s.ground_east_m_s, s.ground_north_m_s));
      if (track_deg < 0) track_deg += 360.0;
      x.extensions["TAS"] = std::lround(100.0 * std::max(0.0, tas_kmh));
      x.extensions["GSP"] = std::lround(100.0 * gs_kmh);
      x.extensions["TRT"] = std::lround(track_deg) % 360;
      x.extensions["VAT"] = std::lround(100.0 * std::clamp(vario + o.vario_sd_m_s * noise.normal(), -99.99, 99.99));
    }
    x.line = static_cast<int>(log.fixes.size());
    log.fixes.push_back(std::move(x));
  }
  return log;
}

nlohmann::json truth_json(const SimulatedFlight& f, const flightlog::Flight& log, const physics::ThermalField& field,
                          const LoggerOptions& o) {
  nlohmann::json j;
  j["format"] = "updraft simulated flight truth, version 1";
  j["glider_type"] = f.type.name;
  j["id"] = f.id;
  j["interval_s"] = o.interval_s;
  j["tas"] = o.tas;
  j["origin"] = {{"latitude_deg", o.origin_latitude_deg}, {"longitude_deg", o.origin_longitude_deg}};
  j["wind"] = {{"east_m_s", f.wind_east_m_s}, {"north_m_s", f.wind_north_m_s}};
  const auto [a, b, c] = f.type.polar.coefficients();
  j["polar"] = {{"a_s_m", a}, {"b", b}, {"c_m_s", c}, {"cruise_m_s", f.type.cruise_m_s}};
  const auto every = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(o.interval_s / f.step_s)));
  nlohmann::json fixes;
  for (const char* k : {"t_s", "w_m_s", "gust_m_s", "x_m", "y_m", "z_m"}) fixes[k] = nlohmann::json::array();
  fixes["circling"] = nlohmann::json::array();
  for (std::size_t k = 0, n = 0; k < f.steps.size() && n < log.fixes.size(); k += every, ++n) {
    const auto& s = f.steps[k];
    fixes["t_s"].push_back(s.t_s);
    fixes["w_m_s"].push_back(std::round(s.w_thermal_m_s * 1e4) / 1e4);
    fixes["gust_m_s"].push_back(std::round(s.gust_m_s * 1e4) / 1e4);
    fixes["x_m"].push_back(std::round(s.x_m * 10) / 10);
    fixes["y_m"].push_back(std::round(s.y_m * 10) / 10);
    fixes["z_m"].push_back(std::round(s.z_m * 10) / 10);
    fixes["circling"].push_back(s.circling);
  }
  j["fixes"] = fixes;
  const double z0 = f.steps.empty() ? 0.0 : f.steps.front().z_m;
  const double end_s = f.steps.empty() ? 0.0 : f.steps.back().t_s;
  nlohmann::json thermals = nlohmann::json::array();
  const auto views0 = field.views(z0, 0.0);
  for (std::size_t i = 0; i < field.size(); ++i) {
    nlohmann::json t;
    t["id"] = i;
    t["radius_m"] = views0[i].radius_m;
    t["peak_m_s"] = views0[i].peak_m_s;
    for (double ts = 0.0; ts <= end_s + 1e-9; ts += 60.0) {
      const auto c = field.at_time(i, ts);
      t["centre"].push_back({{"t_s", ts}, {"x_m", std::round(c.x_m * 10) / 10}, {"y_m", std::round(c.y_m * 10) / 10}});
    }
    thermals.push_back(t);
  }
  j["thermals"] = thermals;
  return j;
}

}  // namespace updraft::simulation
