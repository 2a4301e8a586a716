#include "flightlog/reading.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "detection/kinematics.h"
#include "physics/geo.h"
#include "util/error.h"
#include "util/median.h"
#include "util/units.h"

namespace updraft::flightlog {

namespace {

/// The fewest circles whose wind gives an airspeed to estimate the polar with.
constexpr std::size_t kMinWindCircles = 3;

/// The kept fixes as a path in the local frame, on the clock of the log's first fix.
struct Path {
  std::vector<std::size_t> fix;
  std::vector<double> t_s, x_m, y_m, z_m;
  std::size_t size() const { return fix.size(); }
  void erase(std::size_t i) {
    const auto at = [i](auto& v) { v.erase(v.begin() + static_cast<std::ptrdiff_t>(i)); };
    at(fix); at(t_s); at(x_m); at(y_m); at(z_m);
  }
};

double altitude_of(const Fix& f, AltitudeSource s) {
  return s == AltitudeSource::kGnss ? f.gnss_altitude_m : f.pressure_altitude_m;
}

/// The barometer's height unless it is absent (0 in most fixes) or frozen (the same value
/// while the GNSS altitude moves); then the GNSS's. Throws if neither has a height.
AltitudeSource choose_altitude(const Flight& flight, FlightReading& r) {
  const auto& fx = flight.fixes;
  const std::size_t n = fx.size();
  std::size_t zero_p = 0, zero_g = 0;
  double lo_p = 1e300, hi_p = -1e300, lo_g = 1e300, hi_g = -1e300;
  for (const auto& f : fx) {
    if (f.pressure_altitude_m == 0.0) ++zero_p;
    else { lo_p = std::min(lo_p, f.pressure_altitude_m); hi_p = std::max(hi_p, f.pressure_altitude_m); }
    if (f.gnss_altitude_m == 0.0) ++zero_g;
    else { lo_g = std::min(lo_g, f.gnss_altitude_m); hi_g = std::max(hi_g, f.gnss_altitude_m); }
  }
  const double range_g = zero_g < n ? hi_g - lo_g : 0.0;
  // Stretches where the barometer repeats one value for a minute or more while the GNSS
  // altitude moves 50 m or more: frozen.
  double frozen_s = 0.0;
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    double g_lo = fx[i].gnss_altitude_m, g_hi = g_lo;
    while (j + 1 < n && fx[j + 1].pressure_altitude_m == fx[i].pressure_altitude_m) {
      ++j;
      g_lo = std::min(g_lo, fx[j].gnss_altitude_m);
      g_hi = std::max(g_hi, fx[j].gnss_altitude_m);
    }
    const double span_s = static_cast<double>(fx[j].utc_us - fx[i].utc_us) * 1e-6;
    if (fx[i].pressure_altitude_m != 0.0 && span_s >= 60.0 && g_hi - g_lo >= 50.0) frozen_s += span_s;
    i = j + 1;
  }
  const double flight_s = static_cast<double>(fx.back().utc_us - fx.front().utc_us) * 1e-6;
  std::string why;
  if (2 * zero_p > n) {
    why = fmt::format("the pressure altitude is 0 in {} of {} fixes (a logger without a barometer)", zero_p, n);
  } else if (hi_p - lo_p < 5.0 && range_g >= 50.0) {
    why = fmt::format("the pressure altitude stays within {:.0f} m ({:.0f} m) while the GNSS altitude spans {:.0f} m: frozen",
                      hi_p - lo_p, lo_p, range_g);
  } else if (flight_s > 0 && frozen_s > 0.25 * flight_s) {
    why = fmt::format("the pressure altitude is frozen (one value for a minute or more while the GNSS altitude moves 50 m) "
                      "for {:.0f} of the flight's {:.0f} min", frozen_s / 60.0, flight_s / 60.0);
  }
  if (why.empty()) {
    r.read.push_back("height: the pressure altitude (barometer)");
    return AltitudeSource::kPressure;
  }
  if (2 * zero_g > n || range_g < 1.0)
    throw InputError(fmt::format("{}: no height: {}, and the GNSS altitude is 0 in {} of {} fixes{}", flight.path, why, zero_g,
                                 n, zero_g < n ? fmt::format(" and spans {:.0f} m", range_g) : ""));
  r.assumed.push_back(fmt::format("height: the GNSS altitude, since {}", why));
  return AltitudeSource::kGnss;
}

/// The fixes that are fixes: time going forward, a height, no jump no aircraft makes.
Path clean_path(const Flight& flight, AltitudeSource source, const ReadOptions& o, FlightReading& r) {
  const auto& fx = flight.fixes;
  const physics::LocalFrame frame{fx.front().latitude_deg, fx.front().longitude_deg};
  std::size_t invalid = 0;
  for (const auto& f : fx) invalid += !f.valid_3d;
  // Some recorders mark every fix 'V' (2D) and still log good positions: keep them then.
  const bool drop_invalid = 2 * invalid <= fx.size();
  if (invalid && drop_invalid)
    r.dropped.push_back(fmt::format("{} fixes without a valid 3D GNSS fix (validity V) left out", invalid));
  else if (invalid)
    r.assumed.push_back(fmt::format("{} of {} fixes are marked without a valid 3D fix (validity V): kept, since most are",
                                    invalid, fx.size()));
  Path p;
  std::size_t backwards = 0, repeated = 0, no_height = 0;
  int first_backwards = 0, first_no_height = 0;
  std::int64_t last_us = 0;
  for (std::size_t i = 0; i < fx.size(); ++i) {
    const auto& f = fx[i];
    if (drop_invalid && !f.valid_3d) continue;
    if (!p.fix.empty() && f.utc_us <= last_us) {
      if (f.utc_us == last_us) {
        ++repeated;
      } else if (backwards++ == 0) {
        first_backwards = f.line;
      }
      continue;
    }
    const double z = altitude_of(f, source);
    if (z == 0.0) {
      if (no_height++ == 0) first_no_height = f.line;
      continue;
    }
    last_us = f.utc_us;
    p.fix.push_back(i);
    p.t_s.push_back(static_cast<double>(f.utc_us - fx.front().utc_us) * 1e-6);
    p.x_m.push_back(frame.east_m(f.longitude_deg));
    p.y_m.push_back(frame.north_m(f.latitude_deg));
    p.z_m.push_back(z);
  }
  if (backwards > fx.size() / 5)
    throw InputError(fmt::format("{}:{}: time runs backwards in {} of {} fixes (first here): no order to read them in",
                                 flight.path, first_backwards, backwards, fx.size()));
  if (repeated) r.dropped.push_back(fmt::format("{} fixes repeating the time of the one before left out", repeated));
  if (backwards)
    r.dropped.push_back(fmt::format("{}:{}: time runs backwards here: {} fixes earlier than the one before left out",
                                    flight.path, first_backwards, backwards));
  if (no_height)
    r.dropped.push_back(fmt::format("{}:{}: {} altitude 0 here: {} such fixes left out", flight.path, first_no_height,
                                    altitude_source_name(source), no_height));
  // A fix that jumps away and back (too fast to it and from it, while its neighbours are
  // near each other) is a bad fix, in position or in height.
  std::size_t spikes = 0;
  int first_spike = 0;
  for (std::size_t i = 1; i + 1 < p.size();) {
    const auto speed = [&](std::size_t a, std::size_t b) {
      return std::hypot(p.x_m[b] - p.x_m[a], p.y_m[b] - p.y_m[a]) / (p.t_s[b] - p.t_s[a]);
    };
    const auto climb = [&](std::size_t a, std::size_t b) { return std::abs(p.z_m[b] - p.z_m[a]) / (p.t_s[b] - p.t_s[a]); };
    const bool jump = (speed(i - 1, i) > o.max_ground_speed_m_s && speed(i, i + 1) > o.max_ground_speed_m_s &&
                       speed(i - 1, i + 1) <= o.max_ground_speed_m_s) ||
                      (climb(i - 1, i) > o.max_climb_m_s && climb(i, i + 1) > o.max_climb_m_s &&
                       climb(i - 1, i + 1) <= o.max_climb_m_s);
    if (!jump) { ++i; continue; }
    if (spikes++ == 0) first_spike = fx[p.fix[i]].line;
    p.erase(i);
  }
  if (spikes)
    r.dropped.push_back(fmt::format("{}:{}: a fix jumping away and back (faster than {:.0f} m/s or climbing faster than "
                                    "{:.0f} m/s both ways): {} such fixes left out", flight.path, first_spike,
                                    o.max_ground_speed_m_s, o.max_climb_m_s, spikes));
  if (p.size() < 2) throw InputError(fmt::format("{}: {} usable fixes, too few to read a flight from", flight.path, p.size()));
  std::size_t gaps = 0;
  double longest = 0.0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    const double dt = p.t_s[i] - p.t_s[i - 1];
    if (dt > o.gap_s) { ++gaps; longest = std::max(longest, dt); }
  }
  if (gaps)
    r.read.push_back(fmt::format("{} gaps over {:.0f} s between fixes (the longest {:.0f} s): no rate is taken across them", gaps,
                                 o.gap_s, longest));
  return p;
}

/// The raw value of `code` at fix `i`, or NaN.
double raw_at(const Flight& f, std::size_t i, const std::string& code) {
  const auto it = f.fixes[i].extensions.find(code);
  return it == f.fixes[i].extensions.end() ? std::nan("") : static_cast<double>(it->second);
}

/// The index range [j0, j1] of fixes within `window_s` centred on i without a gap, or false.
bool centred(const Path& p, std::size_t i, double window_s, double gap_s, std::size_t* j0, std::size_t* j1) {
  std::size_t a = i, b = i;
  while (a > 0 && p.t_s[a - 1] >= p.t_s[i] - window_s / 2 && p.t_s[a] - p.t_s[a - 1] <= gap_s) --a;
  while (b + 1 < p.size() && p.t_s[b + 1] <= p.t_s[i] + window_s / 2 && p.t_s[b + 1] - p.t_s[b] <= gap_s) ++b;
  if (p.t_s[b] - p.t_s[a] < window_s / 2) return false;
  *j0 = a;
  *j1 = b;
  return true;
}

/// The chord through fix i (from its neighbours) when they are close in time (`max_span_s`):
/// velocity (m/s).
bool chord(const Path& p, std::size_t i, double max_span_s, double* east, double* north) {
  if (i == 0 || i + 1 >= p.size()) return false;
  const double dt = p.t_s[i + 1] - p.t_s[i - 1];
  if (!(dt > 0.0) || dt > max_span_s) return false;
  *east = (p.x_m[i + 1] - p.x_m[i - 1]) / dt;
  *north = (p.y_m[i + 1] - p.y_m[i - 1]) / dt;
  return true;
}

/// `circling` per fix of the path: speeds and tracks are compared in straight flight only, where
/// a chord between fixes seconds apart is as fast as the aircraft and points where it goes.
ExtensionUnit calibrate_on_path(const Flight& flight, const Path& p, const std::vector<bool>& circling,
                                const std::string& code, Quantity q, const WindSeries* wind, const ReadOptions& o) {
  std::vector<double> steps;
  for (std::size_t i = 1; i < p.size(); ++i) steps.push_back(p.t_s[i] - p.t_s[i - 1]);
  const double step_s = median(steps);
  const double max_span_s = std::max(4.0, 2.5 * step_s);
  const double window_s = std::max(o.calibration_window_s, 3.0 * step_s);
  Pairs pairs;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double raw = raw_at(flight, p.fix[i], code);
    if (!std::isfinite(raw)) continue;
    if (q == Quantity::kVerticalSpeed) {
      std::size_t j0 = 0, j1 = 0;
      if (!centred(p, i, window_s, o.gap_s, &j0, &j1)) continue;
      double sum = 0.0;
      std::size_t n = 0;
      for (std::size_t j = j0; j <= j1; ++j) {
        const double v = raw_at(flight, p.fix[j], code);
        if (std::isfinite(v)) { sum += v; ++n; }
      }
      pairs.raw.push_back(sum / static_cast<double>(n));
      pairs.reference.push_back((p.z_m[j1] - p.z_m[j0]) / (p.t_s[j1] - p.t_s[j0]));
      continue;
    }
    double e = 0.0, n = 0.0;
    if (circling[i] || !chord(p, i, max_span_s, &e, &n)) continue;
    if (q == Quantity::kTrack) {
      if (std::hypot(e, n) < 3.0) continue;  // too slow for a track
      pairs.raw.push_back(raw);
      pairs.reference.push_back(std::atan2(e, n));
      continue;
    }
    if (q == Quantity::kAirspeed && wind && !wind->circles().empty()) {
      const auto w = wind->at(p.t_s[i]);
      e -= w.east_m_s;
      n -= w.north_m_s;
    }
    pairs.raw.push_back(raw);
    pairs.reference.push_back(std::hypot(e, n));
  }
  if (q == Quantity::kTrack) return calibrate_track(code, pairs, flight.path);
  return calibrate(code, q, pairs, flight.path);
}

std::string wind_text(double east, double north) {
  double from_deg = rad_to_deg(std::atan2(-east, -north));
  if (from_deg < 0) from_deg += 360.0;
  return fmt::format("{:.1f} m/s from {:03.0f} deg", std::hypot(east, north), from_deg);
}

}  // namespace

const char* altitude_source_name(AltitudeSource s) { return s == AltitudeSource::kGnss ? "GNSS" : "pressure"; }

namespace {

/// The extensions this reader uses, each in the unit the fixes show; null where absent or
/// fitting no unit.
struct Units {
  std::map<std::string, ExtensionUnit> all;
  const ExtensionUnit* tas = nullptr;
  const ExtensionUnit* gsp = nullptr;
  const ExtensionUnit* trt = nullptr;
  const ExtensionUnit* vat = nullptr;
  const ExtensionUnit* var = nullptr;  ///< only without VAT
};

/// Each extension's unit from the fixes (the airspeed last: it is compared with the ground
/// speed less the wind), each noted as used or dropped.
void calibrate_units(const Flight& flight, const Path& p, const std::vector<bool>& circling, const ReadOptions& o,
                     FlightReading& r, Units& u) {
  for (const auto& e : flight.extensions) {
    Quantity q;
    if (!quantity_of(e.code, &q) || u.all.count(e.code)) continue;
    u.all[e.code] = calibrate_on_path(flight, p, circling, e.code, q, &r.wind, o);
  }
  for (const auto& [code, unit] : u.all) {
    r.extensions.push_back(unit);
    (unit.used ? r.estimated : r.dropped).push_back(unit.note);
  }
  const auto use = [&](const char* code) -> const ExtensionUnit* {
    const auto it = u.all.find(code);
    return it != u.all.end() && it->second.used ? &it->second : nullptr;
  };
  u.tas = use("TAS");
  u.gsp = use("GSP");
  u.trt = use("TRT");
  u.vat = use("VAT");
  u.var = u.vat ? nullptr : use("VAR");
}

/// The observation at path point `i`, causal: rates over the last rate_span_s (or the last
/// step, if longer) since `segment_start`; none where it has no airspeed or climb.
std::optional<detection::Observation> observation_at(const Flight& flight, const Path& p, std::size_t i,
                                                     std::size_t segment_start, const Units& u, const WindSeries& wind,
                                                     const ReadOptions& o, bool* wind_from_later) {
  std::size_t j = i - 1;
  while (j > segment_start && p.t_s[i] - p.t_s[j] < o.rate_span_s) --j;
  const double dt = p.t_s[i] - p.t_s[j];
  const std::size_t k = p.fix[i];
  detection::Observation ob;
  ob.t_s = p.t_s[i];
  ob.x_m = p.x_m[i];
  ob.y_m = p.y_m[i];
  ob.z_m = p.z_m[i];
  double ge = (p.x_m[i] - p.x_m[j]) / dt, gn = (p.y_m[i] - p.y_m[j]) / dt;
  if (u.trt) {
    const double v = raw_at(flight, k, "TRT");
    if (std::isfinite(v)) ob.track_rad = v * u.trt->si_per_count;
  }
  double gs = std::hypot(ge, gn);
  if (u.gsp) {
    const double v = raw_at(flight, k, "GSP");
    if (std::isfinite(v)) {
      const double track = std::isfinite(ob.track_rad) ? ob.track_rad : std::atan2(ge, gn);
      gs = v * u.gsp->si_per_count;
      ge = gs * std::sin(track);
      gn = gs * std::cos(track);
    }
  }
  const auto w = wind.at(ob.t_s);
  if (w.known) {
    ob.wind_east_m_s = w.east_m_s;
    ob.wind_north_m_s = w.north_m_s;
    *wind_from_later |= w.from_later;
  }
  double airspeed = std::nan("");
  if (u.tas) airspeed = raw_at(flight, k, "TAS") * u.tas->si_per_count;
  const bool logged_airspeed = std::isfinite(airspeed);
  if (!logged_airspeed) {
    // The mean speed through the air of the steps between fixes over the last
    // airspeed_window_s (a step's own is as noisy as fixes quantised to 0.001' make it;
    // the mean of their lengths, not the length of their mean, holds in a turn too).
    const double we = w.known ? w.east_m_s : 0.0, wn = w.known ? w.north_m_s : 0.0;
    double sum = 0.0;
    std::size_t steps = 0;
    for (std::size_t k = i; k > segment_start && p.t_s[i] - p.t_s[k - 1] <= o.airspeed_window_s; --k) {
      const double step = p.t_s[k] - p.t_s[k - 1];
      sum += std::hypot((p.x_m[k] - p.x_m[k - 1]) / step - we, (p.y_m[k] - p.y_m[k - 1]) / step - wn);
      ++steps;
    }
    airspeed = steps ? sum / static_cast<double>(steps) : std::hypot(ge - we, gn - wn);
  }
  double vz = std::nan("");
  bool te = false;
  if (u.vat) {
    vz = raw_at(flight, k, "VAT") * u.vat->si_per_count;
    te = std::isfinite(vz);
  } else if (u.var) {
    vz = raw_at(flight, k, "VAR") * u.var->si_per_count;
  }
  if (!std::isfinite(vz)) vz = (p.z_m[i] - p.z_m[j]) / dt;
  // Without a logged airspeed its changes are the wind's and the fixes' noise as much as
  // the aircraft's: no total-energy correction from them.
  ob.te_compensated = te || !logged_airspeed;
  ob.m.airspeed_m_s = airspeed;
  ob.m.ground_speed_m_s = gs;
  ob.m.vertical_speed_m_s = vz;
  ob.m.horizontal_airspeed_m_s =
      std::isfinite(airspeed) && std::abs(vz) < airspeed ? std::sqrt(airspeed * airspeed - vz * vz) : detection::kNotMeasured;
  ob.m.flight_path_angle_rad = std::atan2(vz, gs);
  ob.m.alpha_rad = ob.m.lift_to_drag = ob.m.glide_angle_rad = detection::kNotMeasured;
  if (!(airspeed > 0.0) || !std::isfinite(vz)) return std::nullopt;
  return ob;
}

/// What stands in for what the log lacks, and the wind it read from the circles.
void note_assumptions(FlightReading& r, const Units& u, const ReadOptions& o, bool wind_from_later) {
  if (!u.tas)
    r.assumed.push_back(r.wind.circles().empty()
                            ? "airspeed: no TAS and no circle to find the wind from: the ground speed stands in for it"
                            : "airspeed: no TAS: the ground velocity less the circles' wind stands in for it (no "
                              "total-energy correction from its changes)");
  if (!u.vat && !u.var)
    r.assumed.push_back(fmt::format("climb: no vario (VAT, VAR): the {} altitude's slope over {:.0f} s stands in for it",
                                    altitude_source_name(r.altitude), o.rate_span_s));
  else if (u.var)
    r.assumed.push_back("climb: a plain vario (VAR), total-energy corrected from the airspeed's changes where TAS is logged");
  if (wind_from_later)
    r.assumed.push_back(fmt::format("wind: before the first circle ({:.0f} s into the log) the first five circles'",
                                    r.wind.circles().front().end_s));
  r.assumed.push_back("no angle of attack, L/D or glide angle: detectors that use them run without (neuron: set to their "
                      "training mean)");
  if (!r.wind.circles().empty()) {
    const auto all = r.wind.overall();
    double lo = 1e300, hi = 0.0;
    for (const auto& c : r.wind.circles()) {
      const double s = std::hypot(c.east_m_s, c.north_m_s);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
    r.estimated.push_back(fmt::format("wind: {} in the median of {} circles ({:.1f} to {:.1f} m/s circle by circle); the EKF "
                                      "and the locator drift their centres with it", wind_text(all.east_m_s, all.north_m_s),
                                      r.wind.circles().size(), lo, hi));
  }
}

/// The class: the header's word for it, else the speeds it flew.
void read_class(const Flight& flight, const std::vector<bool>& obs_circling, FlightReading& r) {
  const auto& obs = r.track.observations;
  if (auto h = class_from_header(flight)) {
    r.aircraft = *h;
    r.read.push_back("class: " + r.aircraft.reason);
    return;
  }
  std::vector<double> circle_speeds, straight;
  for (const auto& c : r.wind.circles()) circle_speeds.push_back(c.airspeed_m_s);
  for (std::size_t i = 0; i < obs.size(); ++i)
    if (!obs_circling[i]) straight.push_back(obs[i].m.airspeed_m_s);
  r.aircraft = class_from_speeds(circle_speeds, straight);
  r.estimated.push_back("class: " + r.aircraft.reason);
}

/// The straight glides, far from any circling: the mean airspeed and sink of
/// half-overlapping windows of glide_window_s.
std::vector<GlideSample> straight_glides(const std::vector<detection::Observation>& obs, const std::vector<bool>& obs_circling,
                                         const ReadOptions& o) {
  std::vector<GlideSample> glides;
  std::vector<char> near(obs.size(), 0);
  double last_circling = -1e300;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (obs_circling[i]) last_circling = obs[i].t_s;
    near[i] = obs[i].t_s - last_circling < o.straight_margin_s;
  }
  double next_circling = 1e300;
  for (std::size_t i = obs.size(); i-- > 0;) {
    if (obs_circling[i]) next_circling = obs[i].t_s;
    near[i] = near[i] || next_circling - obs[i].t_s < o.straight_margin_s;
  }
  for (std::size_t i = 0; i < obs.size();) {
    std::size_t j = i;
    double sum_v = 0.0;
    bool clean = true;
    while (j + 1 < obs.size() && obs[j + 1].t_s - obs[i].t_s <= o.glide_window_s) {
      ++j;
      clean = clean && !near[j] && obs[j].t_s - obs[j - 1].t_s <= o.gap_s;
      sum_v += obs[j].m.airspeed_m_s;
    }
    const double span = obs[j].t_s - obs[i].t_s;
    if (clean && !near[i] && j > i && span >= 0.5 * o.glide_window_s)
      glides.push_back({sum_v / static_cast<double>(j - i), -(obs[j].z_m - obs[i].z_m) / span});
    i = j > i + 1 ? (i + j) / 2 : i + 1;  // half-overlapping windows
  }
  return glides;
}

/// The polar from the straight glides, drawn toward the class's; the class's own where no
/// airspeed sorts the glides.
void read_polar(FlightReading& r, const std::vector<GlideSample>& glides, bool have_tas, const ReadOptions& o) {
  const auto& profile = detection::class_profile(r.aircraft.aircraft_class);
  if (have_tas || r.wind.circles().size() >= kMinWindCircles) {
    r.polar = fit_polar(glides, profile, o.polar);
  } else {
    r.polar.polar = profile.polar();
    r.polar.note = fmt::format("the {} polar {} (km/h:m/s): no TAS and {} circles to find the wind from (at least {} needed), "
                               "so no airspeed to sort the glides by", detection::aircraft_class_name(profile.aircraft_class),
                               profile.polar_text(), r.wind.circles().size(), kMinWindCircles);
  }
  (r.polar.estimated ? r.estimated : r.assumed).push_back("polar: " + r.polar.note);
}

}  // namespace

FlightReading read_flight(const Flight& flight, const ReadOptions& o) {
  if (flight.fixes.empty()) throw InputError(fmt::format("{}: no fixes (B records)", flight.path));
  FlightReading r;
  for (const auto& [code, u] : flight.unreadable)
    r.dropped.push_back(fmt::format("{}:{}: {} holds no number here: left out of {} fixes", flight.path, u.first_line, code,
                                    u.fixes));
  r.altitude = choose_altitude(flight, r);
  const Path p = clean_path(flight, r.altitude, o, r);

  // Circling from the positions alone, for the wind.
  Track provisional;
  for (std::size_t i = 0; i < p.size(); ++i) {
    detection::Observation ob;
    ob.t_s = p.t_s[i];
    ob.x_m = p.x_m[i];
    ob.y_m = p.y_m[i];
    ob.z_m = p.z_m[i];
    provisional.observations.push_back(ob);
  }
  const auto circling = circling_mask(provisional, o.circling);
  r.wind = WindSeries(circling_wind(p.t_s, p.x_m, p.y_m, circling, o.wind));
  Units units;
  calibrate_units(flight, p, circling, o, r, units);

  bool wind_from_later = false;
  std::size_t segment_start = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (i == 0 || p.t_s[i] - p.t_s[i - 1] > o.gap_s) {
      segment_start = i;
      continue;  // no rate yet
    }
    if (auto ob = observation_at(flight, p, i, segment_start, units, r.wind, o, &wind_from_later)) {
      r.track.observations.push_back(*ob);
      r.track.utc_us.push_back(flight.fixes[p.fix[i]].utc_us);
    }
  }
  if (r.track.observations.empty())
    throw InputError(fmt::format("{}: no fix with a speed and a climb to read (of {} usable)", flight.path, p.size()));
  note_assumptions(r, units, o, wind_from_later);

  const std::vector<bool> obs_circling = circling_mask(r.track, o.circling);
  read_class(flight, obs_circling, r);
  read_polar(r, straight_glides(r.track.observations, obs_circling, o), units.tas != nullptr, o);

  for (const auto* lines : {&r.read, &r.assumed, &r.estimated, &r.dropped})
    r.track.notes.insert(r.track.notes.end(), lines->begin(), lines->end());
  return r;
}

}  // namespace updraft::flightlog
