#include "report/compare_report.h"

#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "report/tables.h"
#include "util/units.h"

namespace updraft::report {
namespace fs = std::filesystem;

std::string with_interval(const simulation::Interval& i, const char* format) {
  if (!std::isfinite(i.value)) return "–";
  return fmt::format("{} [{}, {}]", cell(i.value, format), cell(i.lo, format), cell(i.hi, format));
}


void write_compare_report(const std::vector<ScenarioComparison>& scenarios, const std::string& dir) {
  nlohmann::json j;
  std::ostringstream md;
  md << "# Detectors compared\n\n";
  md << "Every detector on the same simulated flights, the same seeds for every method. Truth: the thermal field's w "
        "at the glider, without the gusts; a core is w >= the scenario's core threshold. Encounter: entering a core "
        "(circling in a thermal enters it again on every turn that leaves it). Delay: from entering a core to the "
        "first \"rising\" within it. False alarm: a \"rising\" episode that starts where the true w <= 0. Rising in "
        "sink: the share of the time the true w <= 0 that the method says \"rising\". Climb against the ideal (closed "
        "loop): the height gained while circling within two radii of a thermal, over what a circle of the same bank "
        "centred on that thermal would gain at the aircraft's circling sink. NEES: the EKF's position error against "
        "its own covariance (2 when consistent). Every score with its 95 % interval in brackets: a percentile "
        "bootstrap over the gliders (2 000 resamples).\n\n";
  for (const auto& sc : scenarios) {
    const auto& spec = *sc.spec;
    const auto& live = spec.proto.live();
    md << fmt::format("## {}\n\n", spec.name());
    md << fmt::format(
        "`{}`: {} gliders per method, {} s each at {} s steps; {} thermal field ({} thermals{}), wind {:.1f} m/s east "
        "{:.1f} m/s north, Dryden vertical gusts {:.2f} m/s RMS; sensor noise (1 sigma): airspeed {:.2f} m/s, vertical "
        "speed {:.2f} m/s; a core is w >= {} m/s.\n\n",
        fs::path(spec.source).filename().string(), sc.gliders, live.duration_s(), live.step_s(),
        config::Live::ThermalModel_Name(live.thermal_model()),
        live.thermal_size() ? live.thermal_size() : static_cast<int>(live.random_thermals()),
        live.thermal_size() ? "" : ", placed at random", live.wind_east_m_s(), live.wind_north_m_s(),
        live.turbulence_sigma_m_s(), spec.noise.airspeed_m_s, spec.noise.vertical_speed_m_s, live.core_threshold_m_s());
    auto& js = j["scenarios"][spec.name()];
    js["experiment"] = spec.source;
    js["gliders"] = sc.gliders;
    for (const auto& c : sc.runs) {
      auto& k = js[c.closed_loop ? "closed_loop" : "open_loop"];
      if (c.closed_loop) {
        k["straight_glide_gain_m_per_h"] = c.straight_glide_gain_m_per_h;
        md << fmt::format("### Closed loop\n\nEach method's gliders circle right at {} deg of bank when it says so (the "
                          "EKF: its own thermalling advice; the others: on \"rising\", leaving after {} s without it, "
                          "once {} s have passed), steering the circle onto the method's estimate where it makes one, "
                          "and fly the course otherwise. Gliding the course without circling: {:+.0f} m per hour.\n\n",
                          live.circling_bank_deg(), live.exit_after_s(), live.min_circling_s(),
                          c.straight_glide_gain_m_per_h);
      } else {
        md << "### Open loop\n\nEvery method sees the same flights along the route.\n\n";
      }
      std::vector<std::string> header{"method", "encounters", "missed", "mean delay (s)", "false alarms per hour",
                                      "rising in sink"};
      if (c.closed_loop) {
        header.insert(header.end(), {"altitude gained per hour (m)", "climb against the ideal", "circling"});
      } else {
        header.insert(header.end(), {"median centre error (m)", "mean NEES"});
      }
      MarkdownTable t(header);
      for (const auto& m : c.methods) {
        std::vector<std::string> row{m.method, fmt::format("{}", m.encounters), with_interval(m.missed_fraction_i, "{:.2f}"),
                                     with_interval(m.mean_delay_i, "{:.1f}"), with_interval(m.false_alarms_per_hour_i, "{:.1f}"),
                                     with_interval(m.rising_in_sink_i, "{:.3f}")};
        if (c.closed_loop) {
          row.push_back(with_interval(m.altitude_gain_i, "{:+.0f}"));
          row.push_back(with_interval(m.climb_fraction_i, "{:.2f}"));
          row.push_back(std::isfinite(m.circling_fraction) ? fmt::format("{:.0f} %", 100 * m.circling_fraction) : "–");
        } else {
          row.push_back(cell(m.median_centre_error_m, "{:.0f}"));
          row.push_back(with_interval(m.nees_i, "{:.1f}"));
        }
        t.row(row);
        k["methods"][m.method] = {{"id", m.id},
                                  {"flights", m.flights},
                                  {"hours", m.hours},
                                  {"encounters", m.encounters},
                                  {"missed", m.missed},
                                  {"missed_fraction", interval_json(m.missed_fraction_i)},
                                  {"mean_delay_s", interval_json(m.mean_delay_i)},
                                  {"max_delay_s", m.max_delay_s},
                                  {"false_alarms_per_hour", interval_json(m.false_alarms_per_hour_i)},
                                  {"rising_in_sink", interval_json(m.rising_in_sink_i)},
                                  {"estimates", m.estimates},
                                  {"estimates_near_a_thermal", m.estimates_near},
                                  {"median_centre_error_m", number_or_null(m.median_centre_error_m)},
                                  {"mean_nees", interval_json(m.nees_i)},
                                  {"altitude_gain_m_per_h", interval_json(m.altitude_gain_i)},
                                  {"climb_fraction_of_ideal", interval_json(m.climb_fraction_i)},
                                  {"circling_fraction", number_or_null(m.circling_fraction)}};
      }
      md << "(missed: a share of the encounters; rising in sink: a share of the time)\n\n" << t.str() << "\n";
    }
    if (!sc.ekf_tuning.empty()) {
      const auto best = simulation::most_consistent(sc.ekf_tuning);
      md << "### The EKF's process noise\n\n";
      md << "The thermal EKF on the same flights with other noises: process noise (q_strength_sd, q_other_sd: "
            "standard deviations added per second, squared; ArduPilot's SOAR_Q1 and SOAR_Q2 are 0.001 and 0.03), "
            "measurement noise r (SOAR_R 0.45 m/s) and the variance of its first guess of the centre (400 m2, as "
            "AP_Soaring). A consistent filter's position NEES averages 2; above 2 it is surer of the centre than it "
            "should be.\n\n";
      std::vector<std::string> header{"q_strength_sd", "q_other_sd", "r (m/s)", "first guess variance (m2)",
                                      "mean NEES (open loop)", "median centre error (m)",
                                      "mean delay (s)", "false alarms per hour"};
      if (sc.ekf_tuning.front().closed_loop) header.insert(header.end(), {"altitude gained per hour (m)", "climb against the ideal"});
      MarkdownTable t(header);
      auto& jt = js["ekf_tuning"];
      jt = nlohmann::json::array();
      for (std::size_t i = 0; i < sc.ekf_tuning.size(); ++i) {
        const auto& e = sc.ekf_tuning[i];
        std::vector<std::string> row{fmt::format("{:g}{}", e.noise.q_strength_sd, best && *best == i ? " (most consistent)" : ""),
                                     fmt::format("{:g}", e.noise.q_other_sd), fmt::format("{:g}", e.noise.r_m_s),
                                     fmt::format("{:g}", e.noise.initial_position_var_m2),
                                     with_interval(e.open_loop.nees_i, "{:.1f}"),
                                     cell(e.open_loop.median_centre_error_m, "{:.0f}"),
                                     with_interval(e.open_loop.mean_delay_i, "{:.1f}"),
                                     with_interval(e.open_loop.false_alarms_per_hour_i, "{:.1f}")};
        nlohmann::json je{{"q_strength_sd", e.noise.q_strength_sd},
                          {"q_other_sd", e.noise.q_other_sd},
                          {"r_m_s", e.noise.r_m_s},
                          {"initial_position_var_m2", e.noise.initial_position_var_m2},
                          {"mean_nees", interval_json(e.open_loop.nees_i)},
                          {"median_centre_error_m", number_or_null(e.open_loop.median_centre_error_m)},
                          {"most_consistent", best && *best == i}};
        if (e.closed_loop) {
          row.push_back(with_interval(e.closed_loop->altitude_gain_i, "{:+.0f}"));
          row.push_back(with_interval(e.closed_loop->climb_fraction_i, "{:.2f}"));
          je["closed_loop_altitude_gain_m_per_h"] = interval_json(e.closed_loop->altitude_gain_i);
          je["closed_loop_nees"] = interval_json(e.closed_loop->nees_i);
        }
        t.row(row);
        jt.push_back(je);
      }
      md << t.str() << "\n";
    }
    md << "Parameters:\n\n";
    for (const auto& m : sc.runs.front().methods) md << "- " << m.method << ": " << m.id << "\n";
    md << "\n";
  }
  if (!scenarios.empty() && !scenarios.front().runs.empty()) {
    CsvWriter csv(dir + "/flights.csv",
                  {"loop", "method", "time_s", "x_m", "y_m", "z_m", "true_w_m_s", "gust_m_s", "verdict", "circling"});
    for (const auto& c : scenarios.front().runs)
      for (std::size_t mi = 0; mi < c.first_flight.size(); ++mi) {
        const auto& f = c.first_flight[mi];
        for (std::size_t k = 0; k < f.t_s.size(); k += 5)  // every fifth step is plenty for a plot
          csv.row({c.closed_loop ? "closed" : "open", c.methods[mi].method, fmt::format("{:.1f}", f.t_s[k]),
                   fmt::format("{:.1f}", f.x_m[k]), fmt::format("{:.1f}", f.y_m[k]), fmt::format("{:.1f}", f.z_m[k]),
                   fmt::format("{:.3f}", f.true_w_m_s[k]), fmt::format("{:.3f}", f.gust_m_s[k]), fmt::format("{}", f.verdict[k]),
                   f.circling[k] ? "1" : "0"});
      }
    csv.close();
  }
  md << "Files: `comparison.json`, `flights.csv` (the first glider of each method, first scenario), `comparison.png`.\n";
  write_json(dir + "/comparison.json", j);
  write_text(dir + "/comparison.md", md.str());
}

}  // namespace updraft::report
