#include "simulation/compare.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <atomic>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "simulation/live.h"
#include "physics/flight.h"
#include "physics/sensors.h"
#include "physics/thermals.h"
#include "physics/turbulence.h"
#include "util/rng.h"
#include "util/units.h"
#include "physics/turn.h"

namespace updraft::simulation {

namespace {

/// The kinematic pilot of the closed loop: the route's straight legs over and over (a
/// course; its circles are left out), or circling right at a fixed bank around a centre
/// that drifts with the wind and is steered onto the detector's estimate of the thermal
/// (as ArduSoar moves its loiter point), where there is one; after a thermal, on along
/// the leg it left.
struct Pilot {
  double x_m, y_m, z_m, heading_rad;
  bool circling = false;
  double cx_m = 0.0, cy_m = 0.0;  ///< circle centre
  double since_rising_s = 0.0, circling_s = 0.0;
  std::size_t leg = 0;
  double leg_done_m = 0.0;
};

struct Course {
  std::vector<std::pair<double, double>> legs;  ///< heading (rad), length (m)
  explicit Course(const config::Live& live) {
    for (const auto& l : live.route())
      if (l.bank_deg() == 0.0) legs.emplace_back(deg_to_rad(l.heading_deg()), l.length_m());
    if (legs.empty()) legs.emplace_back(M_PI / 2, 1e12);
  }
};

struct Flyer {
  std::unique_ptr<detection::Detector> detector;
  physics::DrydenVertical gusts;
  Rng sensor_rng;
};

}  // namespace

namespace {

/// The thermal the glider is in (within two radii of its centre), if any.
std::optional<physics::ThermalField::View> thermal_around(const physics::ThermalField& field, double x, double y, double z,
                                                          double t) {
  std::optional<physics::ThermalField::View> in;
  double near = std::numeric_limits<double>::infinity();
  for (const auto& v : field.views(z, t)) {
    const double d = std::hypot(x - v.x_m, y - v.y_m);
    if (d < 2.0 * v.radius_m && d < near) {
      near = d;
      in = v;
    }
  }
  return in;
}

/// A call's thermal estimate, judged only near a thermal: there is a true centre to
/// compare with.
void judge_estimate(const detection::Call& call, const std::optional<physics::ThermalField::View>& in, GliderScore& gs) {
  if (!call.thermal) return;
  ++gs.estimates;
  if (!in) return;
  const Eigen::Vector2d err(call.thermal->x_m - in->x_m, call.thermal->y_m - in->y_m);
  gs.centre_errors_m.push_back(err.norm());
  ++gs.estimates_near;
  if (call.thermal->covariance) {
    const Eigen::Matrix2d pos = call.thermal->covariance->block<2, 2>(2, 2);
    gs.nees.push_back(err.dot(pos.ldlt().solve(err)));
  }
}

/// The closed-loop pilot's step: whether to circle, and where that takes it.
/// `call` is the method's, `centre` the common locator's (under the common rule).
void fly_pilot(Pilot& p, const Course& course, const config::Live& live, const physics::GlideState& s, double bank, double dt,
               bool says_rising, bool own, const std::optional<detection::Call>& call,
               const std::optional<detection::Call>& centre, GliderScore& gs) {
  // The pilot: advice from the method where it gives it (its own rule), else enter on
  // "rising" and leave after exit_after_s without it (once min_circling_s has passed).
  p.since_rising_s = says_rising ? 0.0 : p.since_rising_s + dt;
  bool want = p.circling;
  if (own && call && call->thermalling) {
    want = *call->thermalling;
  } else if (!p.circling && says_rising) {
    want = true;
  } else if (p.circling && p.circling_s >= live.min_circling_s() && p.since_rising_s >= live.exit_after_s()) {
    want = false;
  }
  const double r_m = physics::turn_radius_m(s.horizontal_airspeed_m_s, bank);
  if (want && !p.circling) {  // roll in: the centre is r to the right
    p.cx_m = p.x_m + r_m * std::cos(p.heading_rad);
    p.cy_m = p.y_m - r_m * std::sin(p.heading_rad);
    p.circling_s = 0.0;
  }
  if (!want && p.circling) p.heading_rad = course.legs[p.leg].first;  // roll out onto the course
  p.circling = want;
  if (p.circling) {
    gs.circling_s += dt;
    p.circling_s += dt;
    // On around the circle, whose centre moves with the air (the angle about the centre
    // before it moves: over ground the glider goes at its airspeed plus the wind).
    const double ang = std::atan2(p.x_m - p.cx_m, p.y_m - p.cy_m) + s.horizontal_airspeed_m_s / r_m * dt;
    // Steer the circle onto the estimate (the method's own, or the common locator's), at
    // most at half the airspeed.
    const auto& estimate = own ? (call ? call->thermal : std::nullopt) : (centre ? centre->thermal : std::nullopt);
    if (estimate) {
      const double dx = estimate->x_m - p.cx_m, dy = estimate->y_m - p.cy_m;
      const double d = std::hypot(dx, dy), step = std::min(d, 0.5 * s.horizontal_airspeed_m_s * dt);
      if (d > 0) {
        p.cx_m += dx / d * step;
        p.cy_m += dy / d * step;
      }
    }
    p.cx_m += live.wind_east_m_s() * dt;
    p.cy_m += live.wind_north_m_s() * dt;
    p.x_m = p.cx_m + r_m * std::sin(ang);
    p.y_m = p.cy_m + r_m * std::cos(ang);
    p.heading_rad = ang + M_PI / 2;
  } else {
    p.heading_rad = course.legs[p.leg].first;
    p.x_m += (s.horizontal_airspeed_m_s * std::sin(p.heading_rad) + live.wind_east_m_s()) * dt;
    p.y_m += (s.horizontal_airspeed_m_s * std::cos(p.heading_rad) + live.wind_north_m_s()) * dt;
    p.leg_done_m += s.horizontal_airspeed_m_s * dt;
    if (p.leg_done_m >= course.legs[p.leg].second) {
      p.leg = (p.leg + 1) % course.legs.size();
      p.leg_done_m = 0.0;
    }
  }
  p.z_m += s.vertical_speed_m_s * dt;
}

/// The flight's calls scored against its truth.
void score_calls(const std::vector<TruthSample>& truth, const std::vector<DetectionSample>& calls, const config::Live& live,
                 GliderScore& gs) {
  ScoringOptions so;
  so.core_threshold_m_s = live.core_threshold_m_s();
  const auto score = score_flight(truth, calls, so);
  gs.hours = truth.empty() ? 0.0 : (truth.back().t_s - truth.front().t_s) / 3600.0;
  gs.encounters = score.encounters.size();
  gs.missed = score.missed;
  gs.false_alarms = score.false_alarms;
  for (const auto& e : score.encounters)
    if (e.detected) {
      ++gs.detected;
      gs.delay_sum_s += e.delay_s;
      gs.max_delay_s = std::max(gs.max_delay_s, e.delay_s);
    }
}

/// One glider of one method, flown and scored; `trace` filled for the first glider.
GliderScore fly_glider(const experiment::ExperimentSpec& spec, const std::vector<physics::RouteLeg>& legs,
                       const detection::SinkPolar& polar, const CompareOptions& options, detection::Method method, unsigned g,
                       bool closed_loop, FlightTrace* trace, std::string* id) {
  const auto& live = spec.proto.live();
  const double dt = live.step_s();
  const auto steps = static_cast<std::size_t>(std::llround(live.duration_s() / dt));
  const physics::SensorModel sensors(spec.aircraft, spec.noise);
  const auto still = physics::steady_glide(spec.aircraft, options.alpha_rad, {}, live.start_altitude_m());
  const double bank = deg_to_rad(live.circling_bank_deg());
  const Course course(live);
  const double heading0 = course.legs.front().first;
  detection::DetectorOptions o = options.detector;
  const auto own_options = options.per_method.find(method);
  if (own_options != options.per_method.end()) {
    o = own_options->second;
  } else if (method == detection::Method::kLearned) {
    o.model = options.learned_model;  // (the base's model is the neuron's)
  }
  o.method = method;
  const std::uint64_t seed = derive_seed(live.seed(), g);  // the same for every method
  // Each glider's own thermals (random ones placed afresh by its seed), and its own start
  // within start_spread_m: no two gliders meet the same field the same way.
  const auto field = make_thermal_field(spec, derive_seed(seed, name_key("field")));
  Rng start(derive_seed(seed, name_key("start")));
  const double spread_r = live.start_spread_m() * std::sqrt(start.uniform01()), spread_a = start.uniform(0.0, 2.0 * M_PI);
  const double x0 = spread_r * std::sin(spread_a), spread_y = spread_r * std::cos(spread_a);
  // The common closed-loop rule centres every method's circles with the same locator.
  auto centring = detection::make_detector([&] {
    detection::DetectorOptions l;
    l.method = detection::Method::kLocator;
    return l;
  }(), polar);
  Flyer f{detection::make_detector(o, polar),
          physics::DrydenVertical(live.turbulence_sigma_m_s(), live.turbulence_length_m(), still.airspeed_m_s, dt,
                                  derive_seed(seed, name_key("gusts"))),
          Rng(derive_seed(seed, name_key("sensors")))};
  if (id) *id = f.detector->id();
  const double y0 = -live.glider_spacing_m() * g + spread_y;  // open loop: start positions like updraft live's fleet
  physics::RouteFlight route(spec.aircraft, options.alpha_rad, legs, {0.0, x0, y0, live.start_altitude_m(), heading0, 0.0});
  Pilot p{x0, y0, live.start_altitude_m(), heading0};
  std::vector<TruthSample> truth;
  std::vector<DetectionSample> calls;
  GliderScore gs;
  double t = 0.0;
  for (std::size_t k = 0; k < steps; ++k, t += dt) {
    if (!closed_loop && route.finished()) break;
    if (closed_loop && p.z_m <= 0.0) break;  // landed
    const double x = closed_loop ? p.x_m : route.pose().x_m;
    const double y = closed_loop ? p.y_m : route.pose().y_m;
    const double z = closed_loop ? p.z_m : route.pose().z_m;
    const double w_thermal = field.vertical_m_s(x, y, z, t);
    const double gust = f.gusts.next();
    physics::GlideState s;
    if (closed_loop) {
      const double tail_m_s = live.wind_east_m_s() * std::sin(p.heading_rad) + live.wind_north_m_s() * std::cos(p.heading_rad);
      s = p.circling ? physics::steady_turn(spec.aircraft, options.alpha_rad, bank, {w_thermal + gust, tail_m_s}, z)
                     : physics::steady_glide(spec.aircraft, options.alpha_rad, {w_thermal + gust, tail_m_s}, z);
    } else {
      s = route.step(dt, {w_thermal + gust, live.wind_east_m_s(), live.wind_north_m_s()});
    }
    detection::Observation obs;
    obs.t_s = t;
    obs.x_m = x;
    obs.y_m = y;
    obs.z_m = z;
    obs.m = sensors.measure(s, f.sensor_rng);
    obs.te_compensated = true;  // quasi-steady: the airspeed does not change
    obs.wind_east_m_s = live.wind_east_m_s();  // known here, as an autopilot estimates it
    obs.wind_north_m_s = live.wind_north_m_s();
    const auto call = f.detector->observe(obs);
    const auto centre = options.policy == ClosedLoopPolicy::kCommon ? centring->observe(obs) : std::nullopt;
    truth.push_back({t, w_thermal});
    if (call) calls.push_back({t, call->verdict});
    const bool says_rising = call && call->verdict == learning::Verdict::kRising;
    if (w_thermal <= 0.0) {
      gs.sink_s += dt;
      if (says_rising) gs.rising_in_sink_s += dt;
    }
    const auto in = thermal_around(field, x, y, z, t);
    if (call) judge_estimate(*call, in, gs);
    if (trace) {
      trace->t_s.push_back(t);
      trace->x_m.push_back(x);
      trace->y_m.push_back(y);
      trace->z_m.push_back(z);
      trace->true_w_m_s.push_back(w_thermal);
      trace->gust_m_s.push_back(gust);
      trace->verdict.push_back(call ? static_cast<int>(call->verdict) : -1);
      trace->circling.push_back(p.circling);
    }
    if (!closed_loop) continue;
    if (p.circling && in) {
      // The ideal: a circle of this bank and speed centred on the thermal, at this sink.
      const double r_m = physics::turn_radius_m(s.horizontal_airspeed_m_s, bank);
      const double sink_m_s = (w_thermal + gust) - s.vertical_speed_m_s;
      const double w_ideal = field.vertical_m_s(in->x_m + r_m, in->y_m, z, t);
      gs.ideal_climb_m += (w_ideal - sink_m_s) * dt;
      gs.climb_in_thermal_m += (w_thermal - sink_m_s) * dt;  // the gusts are neither's doing
      gs.circling_in_thermal_s += dt;
    }
    fly_pilot(p, course, live, s, bank, dt, says_rising, options.policy == ClosedLoopPolicy::kOwn, call, centre, gs);
  }
  score_calls(truth, calls, live, gs);
  if (closed_loop) gs.gain_m = p.z_m - live.start_altitude_m();
  return gs;
}

MethodComparison aggregate(std::string method, std::string id, std::vector<GliderScore> gliders, bool closed_loop,
                           std::uint64_t seed) {
  MethodComparison mc;
  mc.method = std::move(method);
  mc.id = std::move(id);
  std::vector<double> hours, alarms, delays, detected, missed, encounters, sink, rising_sink, gain, climb, ideal;
  std::vector<double> centre_errors, nees;
  std::vector<double> nees_sum, nees_count;
  double circling_s = 0.0;
  for (const auto& g : gliders) {
    ++mc.flights;
    mc.hours += g.hours;
    mc.encounters += g.encounters;
    mc.missed += g.missed;
    mc.estimates += g.estimates;
    mc.estimates_near += g.estimates_near;
    mc.max_delay_s = std::max(mc.max_delay_s, g.max_delay_s);
    circling_s += g.circling_s;
    hours.push_back(g.hours);
    alarms.push_back(static_cast<double>(g.false_alarms));
    delays.push_back(g.delay_sum_s);
    detected.push_back(static_cast<double>(g.detected));
    missed.push_back(static_cast<double>(g.missed));
    encounters.push_back(static_cast<double>(g.encounters));
    sink.push_back(g.sink_s);
    rising_sink.push_back(g.rising_in_sink_s);
    gain.push_back(g.gain_m);
    climb.push_back(g.climb_in_thermal_m);
    ideal.push_back(g.ideal_climb_m);
    double ns = 0.0;
    for (double v : g.nees) ns += v;
    nees_sum.push_back(ns);
    nees_count.push_back(static_cast<double>(g.nees.size()));
    centre_errors.insert(centre_errors.end(), g.centre_errors_m.begin(), g.centre_errors_m.end());
    nees.insert(nees.end(), g.nees.begin(), g.nees.end());
  }
  mc.false_alarms_per_hour_i = ratio_interval(alarms, hours, derive_seed(seed, 1));
  mc.mean_delay_i = ratio_interval(delays, detected, derive_seed(seed, 2));
  mc.missed_fraction_i = ratio_interval(missed, encounters, derive_seed(seed, 3));
  mc.rising_in_sink_i = ratio_interval(rising_sink, sink, derive_seed(seed, 4));
  mc.false_alarms_per_hour = mc.hours > 0 ? mc.false_alarms_per_hour_i.value : 0.0;
  mc.mean_delay_s = std::isfinite(mc.mean_delay_i.value) ? mc.mean_delay_i.value : 0.0;
  if (!centre_errors.empty()) {
    std::sort(centre_errors.begin(), centre_errors.end());
    mc.median_centre_error_m = learning::percentile_sorted(centre_errors, 50.0);
  }
  if (!nees.empty()) {
    mc.nees_i = ratio_interval(nees_sum, nees_count, derive_seed(seed, 5));
    mc.mean_nees = mc.nees_i.value;
  }
  if (closed_loop && mc.hours > 0) {
    mc.altitude_gain_i = ratio_interval(gain, hours, derive_seed(seed, 6));
    mc.altitude_gain_m_per_h = mc.altitude_gain_i.value;
    mc.climb_fraction_i = ratio_interval(climb, ideal, derive_seed(seed, 7));
    mc.circling_fraction = circling_s / (mc.hours * 3600.0);
  }
  mc.gliders = std::move(gliders);
  return mc;
}

}  // namespace

std::vector<EkfTuning> tune_ekf(const experiment::ExperimentSpec& spec, const detection::SinkPolar& polar, const CompareOptions& options,
                                const std::vector<EkfNoise>& grid) {
  std::vector<EkfTuning> out;
  for (const auto& n : grid) {
    CompareOptions o = options;
    o.methods = {detection::Method::kEkf};
    o.detector.ekf.q_strength_sd = n.q_strength_sd;
    o.detector.ekf.q_other_sd = n.q_other_sd;
    o.detector.ekf.r_m_s = n.r_m_s;
    o.detector.ekf.initial_position_var = n.initial_position_var_m2;
    EkfTuning t{n, {}, std::nullopt};
    o.closed_loop = false;
    t.open_loop = std::move(compare_detectors(spec, polar, o).methods.front());
    if (spec.proto.live().closed_loop()) {
      o.closed_loop = true;
      t.closed_loop = std::move(compare_detectors(spec, polar, o).methods.front());
    }
    out.push_back(std::move(t));
  }
  return out;
}

std::optional<std::size_t> most_consistent(const std::vector<EkfTuning>& tunings) {
  std::optional<std::size_t> best;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < tunings.size(); ++i) {
    const double nees = tunings[i].open_loop.mean_nees;
    if (!(nees > 0.0)) continue;  // NaN: no estimate
    const double distance = std::abs(std::log(nees / 2.0));
    if (distance < best_distance) {
      best_distance = distance;
      best = i;
    }
  }
  return best;
}

Comparison compare_detectors(const experiment::ExperimentSpec& spec, const detection::SinkPolar& polar, const CompareOptions& options) {
  const auto& live = spec.proto.live();
  const auto legs = make_route(spec);
  const auto still = physics::steady_glide(spec.aircraft, options.alpha_rad, {}, live.start_altitude_m());
  Comparison out;
  out.closed_loop = options.closed_loop;
  out.straight_glide_gain_m_per_h = -still.sink_rate_m_s * 3600.0;
  const unsigned threads =
      std::max(1u, std::min(options.threads ? options.threads : std::thread::hardware_concurrency(), options.gliders));
  for (const auto method : options.methods) {
    std::vector<GliderScore> gliders(options.gliders);
    FlightTrace trace;
    std::string id;
    // Gliders are independent and each has its own seeds: any number of threads gives the
    // same scores.
    std::vector<std::thread> pool;
    std::atomic<unsigned> next{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    for (unsigned w = 0; w < threads; ++w) {
      pool.emplace_back([&] {
        try {
          for (unsigned g; (g = next.fetch_add(1)) < options.gliders;)
            gliders[g] = fly_glider(spec, legs, polar, options, method, g, out.closed_loop, g == 0 ? &trace : nullptr,
                                    g == 0 ? &id : nullptr);
        } catch (...) {
          std::lock_guard lock(failure_mutex);
          failure = std::current_exception();
        }
      });
    }
    for (auto& t : pool) t.join();
    if (failure) std::rethrow_exception(failure);
    out.methods.push_back(aggregate(detection::method_name(method), id, std::move(gliders), out.closed_loop,
                                    derive_seed(live.seed(), name_key(detection::method_name(method)))));
    out.first_flight.push_back(std::move(trace));
  }
  return out;
}

}  // namespace updraft::simulation
