#include "compare.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "experiment/compare.h"
#include "live.h"
#include "util/subprocess.h"
#include "util/units.h"

namespace updraft::cli {
namespace fs = std::filesystem;

namespace {

std::string cell(double v, const char* format) { return std::isfinite(v) ? fmt::format(fmt::runtime(format), v) : "–"; }

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

int run_compare(const CompareCliOptions& options) {
  const auto spec = experiment::load_experiment(options.experiment);
  const std::string dir = options.out_dir.empty() ? "out/" + spec.name() + "-compare" : options.out_dir;
  const std::string model_path =
      options.model.empty() ? train_model(options.experiment, model_root(dir)) : options.model;
  experiment::CompareOptions o;
  o.gliders = options.gliders;
  o.detector.model = learning::load_checkpoint(model_path);
  o.detector.certainty_tolerance = spec.proto.sweep().certainty_tolerance();
  o.alpha_rad = deg_to_rad(o.detector.model->provenance.alpha_deg);
  o.methods = detection::all_methods();
  const auto polar = detection::SinkPolar::from_aircraft(spec.aircraft);
  spdlog::info("{}: {} gliders x {} methods, {} s each, open loop{}", spec.name(), o.gliders, o.methods.size(),
               spec.proto.live().duration_s(), spec.proto.live().closed_loop() ? " and closed loop" : "");
  std::vector<experiment::Comparison> runs;
  o.closed_loop = false;
  runs.push_back(experiment::compare_detectors(spec, polar, o));
  if (spec.proto.live().closed_loop()) {
    o.closed_loop = true;
    runs.push_back(experiment::compare_detectors(spec, polar, o));
  }
  fs::create_directories(dir);
  const auto& live = spec.proto.live();

  nlohmann::json j;
  j["experiment"] = spec.source;
  j["gliders"] = o.gliders;
  for (const auto& c : runs) {
    nlohmann::json& k = j[c.closed_loop ? "closed_loop" : "open_loop"];
    if (c.closed_loop) k["straight_glide_gain_m_per_h"] = c.straight_glide_gain_m_per_h;
    for (const auto& m : c.methods) {
      k["methods"][m.method] = {{"id", m.id},
                                {"flights", m.flights},
                                {"hours", m.hours},
                                {"encounters", m.encounters},
                                {"missed", m.missed},
                                {"mean_delay_s", m.mean_delay_s},
                                {"max_delay_s", m.max_delay_s},
                                {"false_alarms_per_hour", m.false_alarms_per_hour},
                                {"estimates", m.estimates},
                                {"estimates_near_a_thermal", m.estimates_near},
                                {"median_centre_error_m", number_or_null(m.median_centre_error_m)},
                                {"mean_nees", number_or_null(m.mean_nees)},
                                {"altitude_gain_m_per_h", number_or_null(m.altitude_gain_m_per_h)},
                                {"circling_fraction", number_or_null(m.circling_fraction)}};
    }
  }
  std::ofstream(dir + "/comparison.json") << j.dump(2) << "\n";

  {
    std::ofstream csv(dir + "/flights.csv");
    csv << "loop,method,time_s,x_m,y_m,z_m,true_w_m_s,gust_m_s,verdict,circling\n";
    for (const auto& c : runs)
      for (std::size_t mi = 0; mi < c.first_flight.size(); ++mi) {
        const auto& f = c.first_flight[mi];
        for (std::size_t k = 0; k < f.t_s.size(); k += 5)  // every fifth step is plenty for a plot
          csv << fmt::format("{},{},{:.1f},{:.1f},{:.1f},{:.1f},{:.3f},{:.3f},{},{}\n", c.closed_loop ? "closed" : "open",
                             c.methods[mi].method, f.t_s[k], f.x_m[k], f.y_m[k], f.z_m[k], f.true_w_m_s[k],
                             f.gust_m_s[k], f.verdict[k], f.circling[k] ? 1 : 0);
      }
  }

  std::ofstream md(dir + "/comparison.md");
  md << "# Detectors compared: " << spec.name() << "\n\n";
  md << fmt::format(
      "{} gliders per method, {} s each at {} s steps, the same seeds for every method; {} thermal field ({} "
      "thermals{}), wind {:.1f} m/s east {:.1f} m/s north, Dryden vertical gusts {:.2f} m/s RMS (L = {:.0f} m); "
      "sensor noise (1 sigma): airspeed {:.2f} m/s, ground speed {:.2f} m/s, vertical speed {:.2f} m/s, angle of "
      "attack {:.2f} deg (`{}` says where the figures come from).\n\n",
      o.gliders, live.duration_s(), live.step_s(), config::Live::ThermalModel_Name(live.thermal_model()),
      live.thermal_size() ? live.thermal_size() : static_cast<int>(live.random_thermals()),
      live.thermal_size() ? "" : ", placed at random", live.wind_east_m_s(), live.wind_north_m_s(),
      live.turbulence_sigma_m_s(), live.turbulence_length_m(), spec.noise.airspeed_m_s, spec.noise.ground_speed_m_s,
      spec.noise.vertical_speed_m_s, rad_to_deg(spec.noise.alpha_rad), fs::path(spec.source).filename().string());
  md << "Truth: the thermal field's w at the glider, without the gusts; a core is w >= "
     << live.core_threshold_m_s() << " m/s. Encounter: entering a core (circling in a thermal enters it again on "
     << "every turn that leaves it). Delay: from entering a core to the first \"rising\" within it. "
     << "False alarm: a \"rising\" episode that starts where the true w <= 0. Centre error: the estimate to the "
        "centre of the thermal the glider is in (within two of its radii; estimates elsewhere are not judged). NEES: "
        "the EKF's position error against its own covariance (2 when consistent).\n\n";
  for (const auto& c : runs) {
    md << (c.closed_loop
               ? fmt::format("## Closed loop\n\nEach method's gliders circle right at {} deg of bank when it says so "
                             "(the EKF: its own thermalling advice; the others: on \"rising\", leaving after {} s "
                             "without it, once {} s have passed), steering the circle onto the method's estimate "
                             "where it makes one, and fly the course otherwise: the same seeds, different flights.\n\n",
                             live.circling_bank_deg(), live.exit_after_s(), live.min_circling_s())
               : std::string("## Open loop\n\nEvery method sees the same flights along the route.\n\n"));
    md << "| method | encounters | missed | mean / max delay (s) | false alarms per hour | estimates (near a thermal) | median centre error (m) | mean NEES |"
       << (c.closed_loop ? " altitude gained per hour (m) | circling |\n|---|---|---|---|---|---|---|---|---|---|\n"
                         : "\n|---|---|---|---|---|---|---|---|\n");
    for (const auto& m : c.methods) {
      md << fmt::format("| {} | {} | {} | {:.1f} / {:.1f} | {:.1f} | {} ({}) | {} | {} |", m.method, m.encounters,
                        m.missed, m.mean_delay_s, m.max_delay_s, m.false_alarms_per_hour, m.estimates, m.estimates_near,
                        cell(m.median_centre_error_m, "{:.0f}"), cell(m.mean_nees, "{:.1f}"));
      if (c.closed_loop)
        md << fmt::format(" {} | {} |", cell(m.altitude_gain_m_per_h, "{:+.0f}"),
                          std::isfinite(m.circling_fraction) ? fmt::format("{:.0f} %", 100 * m.circling_fraction) : "–");
      md << "\n";
    }
    if (c.closed_loop)
      md << fmt::format("\nGliding the course without circling: {:+.0f} m per hour.\n", c.straight_glide_gain_m_per_h);
    md << "\n";
    for (const auto& m : c.methods)
      spdlog::info("  {} {:8} {} encounters, {} missed, delay {:.1f} s, {:.1f} false alarms/h{}",
                   c.closed_loop ? "closed" : "open", m.method, m.encounters, m.missed, m.mean_delay_s,
                   m.false_alarms_per_hour,
                   std::isfinite(m.altitude_gain_m_per_h) ? fmt::format(", {:+.0f} m/h", m.altitude_gain_m_per_h) : "");
  }
  md << "Parameters:\n\n";
  for (const auto& m : runs.front().methods) md << "- " << m.method << ": " << m.id << "\n";
  md << "\nFiles: `comparison.json`, `flights.csv` (the first glider of each method), `comparison.png`.\n";
  md.close();

  if (options.plots) {
    SpawnOptions so;
    so.output = SpawnOptions::Output::kLogFile;
    so.log_file = dir + "/plot.log";
    if (Subprocess({"/usr/bin/python3", std::string(UPDRAFT_SOURCE_DIR) + "/scripts/plot_compare.py", dir}, so)
            .wait(std::chrono::minutes(5)) != 0) {
      spdlog::warn("the comparison plot failed; see {}/plot.log", dir);
    } else {
      fs::remove(dir + "/plot.log");
    }
  }
  spdlog::info("comparison in {}/comparison.md", dir);
  return 0;
}

}  // namespace updraft::cli
