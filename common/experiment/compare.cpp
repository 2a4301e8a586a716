#include "experiment/compare.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "experiment/live.h"
#include "physics/flight.h"
#include "physics/sensors.h"
#include "physics/thermals.h"
#include "physics/turbulence.h"
#include "util/units.h"

namespace updraft::experiment {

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

Comparison compare_detectors(const ExperimentSpec& spec, const detection::SinkPolar& polar, const CompareOptions& options) {
  const auto& live = spec.proto.live();
  const auto field = make_thermal_field(spec);
  const auto legs = make_route(spec);
  const double dt = live.step_s();
  const auto steps = static_cast<std::size_t>(std::llround(live.duration_s() / dt));
  const physics::SensorModel sensors(spec.aircraft, spec.noise);
  const auto still = physics::steady_glide(spec.aircraft, options.alpha_rad, {}, live.start_altitude_m());
  const double bank = deg_to_rad(live.circling_bank_deg());
  const Course course(live);
  const double heading0 = course.legs.front().first;

  Comparison out;
  out.closed_loop = options.closed_loop;
  out.straight_glide_gain_m_per_h = -still.sink_rate_m_s * 3600.0;
  for (std::size_t mi = 0; mi < options.methods.size(); ++mi) {
    const auto method = options.methods[mi];
    MethodComparison mc;
    mc.method = detection::method_name(method);
    std::vector<double> delays, centre_errors, nees;
    double circling_time_s = 0.0, gain_m = 0.0;
    for (unsigned g = 0; g < options.gliders; ++g) {
      detection::DetectorOptions o = options.detector;
      o.method = method;
      const std::uint64_t seed = derive_seed(live.seed(), g);  // the same for every method
      Flyer f{detection::make_detector(o, polar),
              physics::DrydenVertical(live.turbulence_sigma_m_s(), live.turbulence_length_m(), still.airspeed_m_s, dt,
                                      derive_seed(seed, name_key("gusts"))),
              Rng(derive_seed(seed, name_key("sensors")))};
      mc.id = f.detector->id();
      const double y0 = -live.glider_spacing_m() * g;  // open loop: start positions like updraft live's fleet
      physics::RouteFlight route(spec.aircraft, options.alpha_rad, legs,
                                 {0.0, 0.0, y0, live.start_altitude_m(), heading0, 0.0});
      Pilot p{0.0, y0, live.start_altitude_m(), heading0};
      std::vector<TruthSample> truth;
      std::vector<DetectionSample> calls;
      FlightTrace trace;
      double t = 0.0;
      for (std::size_t k = 0; k < steps; ++k, t += dt) {
        if (!out.closed_loop && route.finished()) break;
        if (out.closed_loop && p.z_m <= 0.0) break;  // landed
        const double x = out.closed_loop ? p.x_m : route.pose().x_m;
        const double y = out.closed_loop ? p.y_m : route.pose().y_m;
        const double z = out.closed_loop ? p.z_m : route.pose().z_m;
        const double w_thermal = field.vertical_m_s(x, y, z, t);
        const double gust = f.gusts.next();
        physics::GlideState s;
        if (out.closed_loop) {
          const double tail_m_s =
              live.wind_east_m_s() * std::sin(p.heading_rad) + live.wind_north_m_s() * std::cos(p.heading_rad);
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
        truth.push_back({t, w_thermal});
        if (call) calls.push_back({t, call->verdict});
        if (call && call->thermal) {
          ++mc.estimates;
          // Judged only near a thermal (the glider within two radii of its centre): there is
          // a true centre to compare with. Estimates elsewhere chase noise or sink.
          double near = std::numeric_limits<double>::infinity();
          Eigen::Vector2d err(0, 0);
          for (const auto& v : field.views(z, t)) {
            const double d = std::hypot(x - v.x_m, y - v.y_m);
            if (d < 2.0 * v.radius_m && d < near) {
              near = d;
              err = {call->thermal->x_m - v.x_m, call->thermal->y_m - v.y_m};
            }
          }
          const double best = std::isfinite(near) ? err.norm() : near;
          if (std::isfinite(best)) {
            centre_errors.push_back(best);
            ++mc.estimates_near;
          }
          if (call->thermal->covariance && std::isfinite(best)) {
            const Eigen::Matrix2d pos = call->thermal->covariance->block<2, 2>(2, 2);
            nees.push_back(err.dot(pos.ldlt().solve(err)));
          }
        }
        if (g == 0) {
          trace.t_s.push_back(t);
          trace.x_m.push_back(x);
          trace.y_m.push_back(y);
          trace.z_m.push_back(z);
          trace.true_w_m_s.push_back(w_thermal);
          trace.gust_m_s.push_back(gust);
          trace.verdict.push_back(call ? static_cast<int>(call->verdict) : -1);
          trace.circling.push_back(p.circling);
        }
        if (!out.closed_loop) continue;
        // The pilot: advice from the method where it gives it, else enter on "rising" and
        // leave after exit_after_s without it (once min_circling_s has passed).
        const bool rising = call && call->verdict == learning::Verdict::kRising;
        p.since_rising_s = rising ? 0.0 : p.since_rising_s + dt;
        bool want = p.circling;
        if (call && call->thermalling) {
          want = *call->thermalling;
        } else if (!p.circling && rising) {
          want = true;
        } else if (p.circling && p.circling_s >= live.min_circling_s() && p.since_rising_s >= live.exit_after_s()) {
          want = false;
        }
        const double r_m = s.horizontal_airspeed_m_s * s.horizontal_airspeed_m_s / (kGravity_m_s2 * std::tan(bank));
        if (want && !p.circling) {  // roll in: the centre is r to the right
          p.cx_m = p.x_m + r_m * std::cos(p.heading_rad);
          p.cy_m = p.y_m - r_m * std::sin(p.heading_rad);
          p.circling_s = 0.0;
        }
        if (!want && p.circling) p.heading_rad = course.legs[p.leg].first;  // roll out onto the course
        p.circling = want;
        if (p.circling) {
          circling_time_s += dt;
          p.circling_s += dt;
          if (call && call->thermal) {  // steer the circle onto the estimate, at most at half the airspeed
            const double dx = call->thermal->x_m - p.cx_m, dy = call->thermal->y_m - p.cy_m;
            const double d = std::hypot(dx, dy), step = std::min(d, 0.5 * s.horizontal_airspeed_m_s * dt);
            if (d > 0) {
              p.cx_m += dx / d * step;
              p.cy_m += dy / d * step;
            }
          }
          p.cx_m += live.wind_east_m_s() * dt;
          p.cy_m += live.wind_north_m_s() * dt;
          const double ang = std::atan2(p.x_m - p.cx_m, p.y_m - p.cy_m) + s.horizontal_airspeed_m_s / r_m * dt;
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
      const double hours = truth.empty() ? 0.0 : (truth.back().t_s - truth.front().t_s) / 3600.0;
      ScoringOptions so;
      so.core_threshold_m_s = live.core_threshold_m_s();
      const auto score = score_flight(truth, calls, so);
      ++mc.flights;
      mc.hours += hours;
      mc.encounters += score.encounters.size();
      mc.missed += score.missed;
      mc.false_alarms_per_hour += static_cast<double>(score.false_alarms);  // summed, divided below
      for (const auto& e : score.encounters)
        if (e.detected) delays.push_back(e.delay_s);
      if (out.closed_loop) gain_m += p.z_m - live.start_altitude_m();
      if (g == 0) out.first_flight.push_back(std::move(trace));
    }
    mc.false_alarms_per_hour = mc.hours > 0 ? mc.false_alarms_per_hour / mc.hours : 0.0;
    if (!delays.empty()) {
      double sum = 0;
      for (double d : delays) sum += d;
      mc.mean_delay_s = sum / static_cast<double>(delays.size());
      mc.max_delay_s = *std::max_element(delays.begin(), delays.end());
    }
    if (!centre_errors.empty()) {
      std::sort(centre_errors.begin(), centre_errors.end());
      mc.median_centre_error_m = learning::percentile_sorted(centre_errors, 50.0);
    }
    if (!nees.empty()) {
      double sum = 0;
      for (double v : nees) sum += v;
      mc.mean_nees = sum / static_cast<double>(nees.size());
    }
    if (out.closed_loop && mc.hours > 0) {
      mc.altitude_gain_m_per_h = gain_m / mc.hours;
      mc.circling_fraction = circling_time_s / (mc.hours * 3600.0);
    }
    out.methods.push_back(std::move(mc));
  }
  return out;
}

}  // namespace updraft::experiment
