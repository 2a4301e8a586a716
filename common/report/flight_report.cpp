#include "report/flight_report.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>

#include "report/tables.h"
#include "util/units.h"

namespace updraft::report {
namespace fs = std::filesystem;

namespace {

/// "32:1.00,39:1.15,52:2.00": the polar at three speeds (km/h:m/s) about its minimum sink.
std::string polar_points_text(const detection::SinkPolar& p) {
  const double v = p.min_sink_airspeed_m_s();
  std::string s;
  for (const double f : {1.0, 1.25, 1.6})
    s += fmt::format("{}{:.0f}:{:.2f}", s.empty() ? "" : ",", 3.6 * f * v, p.sink_m_s(f * v));
  return s;
}

double rising_share(const flightlog::MethodRun& m) {
  std::size_t n = 0;
  for (const auto& c : m.calls) n += c.verdict == learning::Verdict::kRising;
  return m.calls.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(m.calls.size());
}

/// track.csv: every observation, with each method's verdict and output where it made a call.
void write_track_csv(const flightlog::FlightEvaluation& e, const std::string& dir) {
  const auto& obs = e.reading.track.observations;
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

/// What the reader read, assumed, estimated and left out, for score.json.
nlohmann::json reading_json(const flightlog::FlightEvaluation& e) {
  const auto& reading = e.reading;
  nlohmann::json rd;
  rd["altitude"] = flightlog::altitude_source_name(reading.altitude);
  rd["aircraft_class"] = detection::aircraft_class_name(reading.aircraft.aircraft_class);
  rd["aircraft_class_from_header"] = reading.aircraft.from_header;
  rd["aircraft_class_reason"] = reading.aircraft.reason;
  rd["polar_kmh_m_s"] = polar_points_text(*e.polar);
  rd["polar_estimated"] = reading.polar.estimated;
  rd["estimated_polar_kmh_m_s"] = polar_points_text(reading.polar.polar);
  rd["circles"] = reading.wind.circles().size();
  if (!reading.wind.circles().empty()) {
    const auto w = reading.wind.overall();
    rd["wind_east_m_s"] = w.east_m_s;
    rd["wind_north_m_s"] = w.north_m_s;
  }
  for (const auto& u : reading.extensions)
    rd["extensions"][u.code] = {{"used", u.used}, {"unit", u.unit}, {"fit", u.fit}, {"correlation", u.correlation},
                                {"samples", u.samples}, {"note", u.note}};
  rd["read"] = reading.read;
  rd["assumed"] = reading.assumed;
  rd["estimated"] = reading.estimated;
  rd["dropped"] = reading.dropped;
  return rd;
}

/// Each method's scores against the climbs (and the truth, where there is one) into `score`.
void add_method_scores(nlohmann::json& score, const flightlog::FlightEvaluation& e, const FlightResult& r) {
  const auto& reading = e.reading;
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
  if (r.truth) {
    score["truth"] = {{"file", r.truth->path},
                      {"climbs_circled", r.climbs.circled},
                      {"climbs_found", r.climbs.found},
                      {"climbs_spurious", r.climbs.spurious}};
    if (r.truth->wind_m_s && !reading.wind.circles().empty()) {
      const auto w = reading.wind.overall();
      score["truth"]["wind_error_m_s"] =
          std::hypot(w.east_m_s - (*r.truth->wind_m_s)[0], w.north_m_s - (*r.truth->wind_m_s)[1]);
    }
    if (r.truth->polar) {
      const auto& [a, b, c] = *r.truth->polar;
      const double v = r.truth->cruise_m_s;
      score["truth"]["polar_error_at_cruise_m_s"] = e.polar->sink_m_s(v) - ((a * v + b) * v + c);
    }
    for (std::size_t i = 0; i < e.methods.size(); ++i) {
      const auto& ts = r.truth_scores[i];
      score["methods"][e.methods[i].method]["truth"] = {{"encounters", ts.encounters.size()},
                                                        {"missed", ts.missed},
                                                        {"mean_delay_s", ts.mean_delay_s},
                                                        {"max_delay_s", ts.max_delay_s},
                                                        {"false_alarms", ts.false_alarms},
                                                        {"false_alarms_per_hour", ts.false_alarms_per_hour},
                                                        {"flight_hours", ts.flight_hours}};
    }
  }
}

/// The report's section against a simulated log's truth.
void write_truth_section(std::ostream& md, const flightlog::FlightEvaluation& e, const FlightResult& r) {
  const auto& reading = e.reading;
  md << fmt::format("\n## Against the truth\n\nA simulated log (`{}` beside it: the true w at each fix). The glider "
                    "circled in {} climbs of a minute or more that gained 30 m or more; the climbs found in the log "
                    "overlap {} of them, and {} found are not the glider's.\n\n",
                    fs::path(r.truth->path).filename().string(), r.climbs.circled, r.climbs.found, r.climbs.spurious);
  MarkdownTable t({"method", "core encounters", "missed", "mean / max delay (s)", "false alarms per hour"}, "lrrrr");
  for (std::size_t i = 0; i < e.methods.size(); ++i) {
    const auto& ts = r.truth_scores[i];
    t.row({e.methods[i].method, fmt::format("{}", ts.encounters.size()), fmt::format("{}", ts.missed),
           fmt::format("{:.1f} / {:.1f}", ts.mean_delay_s, ts.max_delay_s), fmt::format("{:.1f}", ts.false_alarms_per_hour)});
  }
  md << t.str()
     << "\nA core encounter: entering air whose true w is 1 m/s or more; its delay: until the first \"rising\" in it. A "
        "false alarm: a \"rising\" episode that starts where the true w <= 0 (gusts are not lift).\n";
  // What the reader estimated from the log, against what the simulation flew.
  if (r.truth->wind_m_s && !reading.wind.circles().empty()) {
    const auto w = reading.wind.overall();
    md << fmt::format("\nWind from the circles: {:.2f}, {:.2f} m/s east, north; the truth {:.2f}, {:.2f} m/s (off by {:.2f} "
                      "m/s).\n", w.east_m_s, w.north_m_s, (*r.truth->wind_m_s)[0], (*r.truth->wind_m_s)[1],
                      std::hypot(w.east_m_s - (*r.truth->wind_m_s)[0], w.north_m_s - (*r.truth->wind_m_s)[1]));
  }
  if (r.truth->polar) {
    const auto& [a, b, c] = *r.truth->polar;
    const double v = r.truth->cruise_m_s;
    const double truth = (a * v + b) * v + c, used = e.polar->sink_m_s(v);
    md << fmt::format("Sink at the glider's cruise speed, {:.0f} km/h: {:.2f} m/s in the polar the detectors ran with ({}), "
                      "{:.2f} m/s in the glider's own.\n", 3.6 * v, used, e.polar_source, truth);
  }
}

void write_report(const flightlog::Flight& flight, const flightlog::FlightEvaluation& e, const std::string& dir,
                  const FlightResult& r) {
  const auto& reading = e.reading;
  const auto& obs = reading.track.observations;
  write_track_csv(e, dir);
  nlohmann::json score;
  score["file"] = flight.path;
  score["fixes"] = flight.fixes.size();
  score["observations"] = obs.size();
  score["hours"] = obs.empty() ? 0.0 : (obs.back().t_s - obs.front().t_s) / 3600.0;
  score["polar_kmh_m_s"] = polar_points_text(*e.polar);
  score["polar_source"] = e.polar_source;
  score["notes"] = reading.track.notes;
  score["reading"] = reading_json(e);
  for (const auto& c : e.climbs)
    score["climbs"].push_back({{"start_s", c.start_s}, {"end_s", c.end_s}, {"gain_m", c.gain_m}, {"rate_m_s", c.rate_m_s}});
  add_method_scores(score, e, r);
  write_json(dir + "/score.json", score);

  std::ofstream md(dir + "/report.md");
  md << "# Detectors on a real flight: " << fs::path(flight.path).filename().string() << "\n\n";
  md << fmt::format("{} fixes, {:.2f} h, {:04}-{:02}-{:02}; glider type in the log: '{}'.\n\n", flight.fixes.size(),
                    score["hours"].get<double>(), flight.year, flight.month, flight.day, flight.glider_type);
  const flightlog::ClimbOptions climb;
  md << fmt::format("There is no truth for the air in a real flight. The thermals here are the pilot's circling climbs (the "
                    "track turns {:.0f} deg or more within {:.0f} s, for at least {:.0f} s, gaining at least {:.0f} m). A "
                    "detector is scored by whether it says \"rising\" as each climb starts: the lead is how long before the "
                    "start its \"rising\" episode that is still on began (at most 120 s back, not past the previous climb), "
                    "or, negative, how long after the start it first says \"rising\", and by how often it starts saying "
                    "\"rising\" in straight glides through sinking air (netto averaged over a minute below -0.3 m/s; netto "
                    "needs the polar, so this reference shares the netto-based detectors' view of the air and favours "
                    "them).\n\n",
                    rad_to_deg(climb.min_turn_rad), climb.window_s, climb.min_duration_s, climb.min_gain_m);
  md << fmt::format("Sink polar: {} (km/h:m/s), {}.\n\n", polar_points_text(*e.polar), e.polar_source);
  const auto list = [&md](const char* heading, const std::vector<std::string>& lines) {
    if (lines.empty()) return;
    md << heading << "\n\n";
    for (const auto& n : lines) md << "- " << n << "\n";
    md << "\n";
  };
  list("What the log says, read as it is:", reading.read);
  list("What stands in for what the log lacks (assumed):", reading.assumed);
  list("What was estimated from the flight itself:", reading.estimated);
  list("What was left out:", reading.dropped);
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
  if (r.truth) write_truth_section(md, e, r);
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

void score_with_truth(FlightResult& r, simulation::FlightTruth truth, const simulation::ScoringOptions& options) {
  r.truth_scores.clear();
  for (const auto& m : r.evaluation.methods) r.truth_scores.push_back(simulation::score_against_truth(truth, m.calls, options));
  r.climbs = simulation::match_climbs(truth, r.evaluation.climbs);
  r.truth = std::move(truth);
}

void write_flight_report(const FlightResult& r, const std::string& dir) { write_report(r.flight, r.evaluation, dir, r); }

void write_flights_summary(const std::vector<FlightResult>& results, const std::string& dir) {
  struct Pool {
    std::size_t logs = 0, climbs = 0, called = 0, encounters = 0, missed = 0, false_alarms = 0, rising_in_sink = 0;
    double hours = 0, sink_hours = 0, delay_sum = 0;
    std::size_t delays = 0;
    std::vector<double> leads;
  };
  // (method, interval, tas) -> pooled
  std::map<std::tuple<std::string, double, bool>, Pool> pools;
  bool any_truth = false;
  for (const auto& r : results) {
    const double interval = r.truth ? r.truth->interval_s : 0.0;
    const auto& units = r.evaluation.reading.extensions;
    const bool tas = r.truth ? r.truth->tas : std::any_of(units.begin(), units.end(), [](const flightlog::ExtensionUnit& u) {
      return u.code == "TAS" && u.used;
    });
    any_truth = any_truth || r.truth.has_value();
    for (std::size_t i = 0; i < r.evaluation.methods.size(); ++i) {
      const auto& m = r.evaluation.methods[i];
      auto& p = pools[{m.method, interval, tas}];
      ++p.logs;
      p.climbs += r.evaluation.climbs.size();
      p.called += m.score.called;
      for (const auto& c : m.score.climbs)
        if (c.called) p.leads.push_back(c.lead_s);
      p.rising_in_sink += m.score.rising_in_sink;
      p.sink_hours += m.score.sink_glide_hours;
      if (r.truth) {
        const auto& t = r.truth_scores[i];
        p.encounters += t.encounters.size();
        p.missed += t.missed;
        p.false_alarms += t.false_alarms;
        p.hours += t.flight_hours;
        for (const auto& e : t.encounters)
          if (e.detected) {
            p.delay_sum += e.delay_s;
            ++p.delays;
          }
      }
    }
  }
  MarkdownTable t(any_truth ? std::vector<std::string>{"method", "fixes every", "TAS", "logs", "climbs called", "median lead (s)",
                                                       "rising starts in sinking glide per hour", "encounters missed (truth)",
                                                       "mean delay (s, truth)", "false alarms per hour (truth)"}
                            : std::vector<std::string>{"method", "fixes every", "TAS", "logs", "climbs called", "median lead (s)",
                                                       "rising starts in sinking glide per hour"},
                  any_truth ? "lrlrrrrrrr" : "lrlrrrr");
  nlohmann::json j = nlohmann::json::array();
  for (auto& [key, p] : pools) {
    const auto& [method, interval, tas] = key;
    std::sort(p.leads.begin(), p.leads.end());
    const double lead = p.leads.empty() ? NAN : p.leads[p.leads.size() / 2];
    const double sink_rate = p.sink_hours > 0 ? static_cast<double>(p.rising_in_sink) / p.sink_hours : NAN;
    std::vector<std::string> row{method, interval > 0 ? fmt::format("{:g} s", interval) : "–", tas ? "yes" : "no",
                                 fmt::format("{}", p.logs), fmt::format("{} / {}", p.called, p.climbs), cell(lead, "{:+.0f}"),
                                 cell(sink_rate, "{:.1f}")};
    nlohmann::json row_j{{"method", method}, {"interval_s", interval}, {"tas", tas}, {"logs", p.logs}, {"climbs", p.climbs},
                         {"climbs_called", p.called}, {"median_lead_s", number_or_null(lead)},
                         {"rising_in_sinking_glide_per_hour", number_or_null(sink_rate)}};
    if (any_truth) {
      const double delay = p.delays ? p.delay_sum / static_cast<double>(p.delays) : NAN;
      const double fa = p.hours > 0 ? static_cast<double>(p.false_alarms) / p.hours : NAN;
      row.push_back(fmt::format("{} / {}", p.missed, p.encounters));
      row.push_back(cell(delay, "{:.1f}"));
      row.push_back(cell(fa, "{:.1f}"));
      row_j["encounters"] = p.encounters;
      row_j["missed"] = p.missed;
      row_j["mean_delay_s"] = number_or_null(delay);
      row_j["false_alarms_per_hour"] = number_or_null(fa);
      row_j["hours"] = p.hours;
    }
    t.row(row);
    j.push_back(row_j);
  }
  write_json(dir + "/flights.json", j);
  write_text(dir + "/flights.md",
             fmt::format("# Detectors on {} flight logs\n\nPer method, fix interval and whether the log has the TAS and "
                         "TE-vario extensions, pooled over the logs. Against the pilot's climbs (as on a real log): climbs "
                         "called, the median lead, \"rising\" starts in straight sinking glide. Against the truth (simulated "
                         "logs): core encounters (true w >= 1 m/s) missed, the mean delay from entering a core to "
                         "\"rising\", and false alarms (a \"rising\" episode that starts where the true w <= 0) per hour. "
                         "Each log's own report is in its folder.\n\n{}",
                         results.size(), t.str()));
}

}  // namespace updraft::report
