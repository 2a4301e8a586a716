#include "simulation/simulate.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "physics/atmosphere.h"
#include "physics/turbulence.h"
#include "util/error.h"
#include "util/rng.h"
#include "util/units.h"
#include "physics/turn.h"

namespace updraft::simulation {

namespace {

double density_ratio(double z_m) {
  return physics::IsaAtmosphere::density_kg_m3(std::clamp(z_m, 0.0, physics::IsaAtmosphere::kMaxAltitude_m)) /
         physics::IsaAtmosphere::kSeaLevelDensity_kg_m3;
}

double wrap_2pi(double a) {
  a = std::fmod(a, 2.0 * M_PI);
  return a < 0 ? a + 2.0 * M_PI : a;
}

}  // namespace

GliderType aircraft_type(const experiment::ExperimentSpec& spec) { return detection::aircraft_type(spec.aircraft); }

GliderType glider_type(const std::string& name, const experiment::ExperimentSpec& spec) {
  return detection::glider_type(name, spec.aircraft);
}

TruthPilot scenario_pilot(const experiment::ExperimentSpec& spec) {
  TruthPilot p;
  p.ceiling_m = 0.8 * spec.proto.live().layer_depth_m();
  p.floor_m = std::min(150.0, 0.5 * spec.proto.live().start_altitude_m());
  return p;
}

double Episode::gain_m(const SimulatedFlight& f) const { return f.steps[last].z_m - f.steps[first].z_m; }
double Episode::duration_s(const SimulatedFlight& f) const { return f.steps[last].t_s - f.steps[first].t_s; }

SimulatedFlight simulate_flight(const experiment::ExperimentSpec& spec, const physics::ThermalField& field, const GliderType& type,
                                const TruthPilot& pilot, double x_m, double y_m, std::uint64_t seed) {
  const auto& live = spec.proto.live();
  SimulatedFlight f(type);
  f.step_s = live.step_s();
  f.wind_east_m_s = live.wind_east_m_s();
  f.wind_north_m_s = live.wind_north_m_s();
  const double dt = f.step_s;
  const auto steps = static_cast<std::size_t>(std::llround(live.duration_s() / dt));
  Rng rng(derive_seed(seed, name_key("pilot")));
  physics::DrydenVertical gusts(live.turbulence_sigma_m_s(), live.turbulence_length_m(), type.cruise_m_s, dt,
                                derive_seed(seed, name_key("gusts")));
  const double half_width = live.field_half_width_m();
  const double speed_gain = rng.uniform(pilot.speed_gain_min, pilot.speed_gain_max);
  double cruise_m_s = type.cruise_m_s;
  double x = x_m, y = y_m, z = live.start_altitude_m();
  double heading = rng.uniform(0.0, 2.0 * M_PI);
  double leg_done_m = 0.0;
  bool circling = false;
  double feel = 0.0;       // low-passed felt lift (w + gust)
  double since_exit_s = pilot.rearm_s;
  double cx = 0.0, cy = 0.0;        // circle centre
  double turned_rad = 0.0, turn_gain_m = 0.0, turn_start_z = 0.0, turn_w_sum = 0.0;
  std::size_t turn_samples = 0;
  unsigned turns = 0, weak_turns = 0;
  double w_mean_turn = 0.0;         // mean felt lift over the last full turn (centring reference)
  // (Drawn only for a blind pilot: a pilot who feels the air flies as it did.)
  double blind_glide_s = pilot.blind ? -pilot.blind_glide_mean_s * std::log(1.0 - rng.uniform01()) : 0.0;
  auto blind_turns = pilot.blind ? static_cast<unsigned>(rng.uniform(pilot.blind_turns_min, pilot.blind_turns_max + 1.0)) : 0u;
  f.steps.reserve(steps);
  for (std::size_t k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    const double w = field.vertical_m_s(x, y, std::max(0.0, z), t);
    const double gust = gusts.next();
    feel += dt / (pilot.feel_tau_s + dt) * (w + gust - feel);
    // Between thermals, the speed to fly: faster where it sinks.
    const double target_m_s =
        type.cruise_m_s * std::clamp(1.0 + speed_gain * std::max(0.0, -feel), 0.95, 1.6);
    cruise_m_s += dt / (pilot.speed_tau_s + dt) * (target_m_s - cruise_m_s);
    const double v = circling ? type.circling_m_s : cruise_m_s;
    const double bank = circling ? type.circling_bank_rad : 0.0;
    const double sink = type.polar.sink_m_s(v, bank, density_ratio(z));
    const double climb = w + gust - sink;
    FlightStep s;
    s.t_s = t;
    s.x_m = x;
    s.y_m = y;
    s.z_m = z;
    s.heading_rad = heading;
    s.bank_rad = bank;
    s.airspeed_m_s = v;
    s.w_thermal_m_s = w;
    s.gust_m_s = gust;
    s.climb_m_s = climb;
    s.circling = circling;
    s.ground_east_m_s = v * std::sin(heading) + f.wind_east_m_s;
    s.ground_north_m_s = v * std::cos(heading) + f.wind_north_m_s;
    f.steps.push_back(s);
    if (z < pilot.floor_m) break;  // landed

    // The pilot decides: on what it feels, or (blind) on a schedule of its own.
    since_exit_s += dt;
    const bool enter = pilot.blind ? since_exit_s >= blind_glide_s : feel >= pilot.enter_m_s && since_exit_s >= pilot.rearm_s;
    if (!circling && enter && z < pilot.ceiling_m - 100.0) {
      circling = true;  // roll in to the right: the centre is a radius to the right
      const double r = physics::turn_radius_m(type.circling_m_s, type.circling_bank_rad);
      cx = x + r * std::cos(heading);
      cy = y - r * std::sin(heading);
      turned_rad = 0.0;
      turn_start_z = z;
      turn_w_sum = 0.0;
      turn_samples = 0;
      turns = 0;
      weak_turns = 0;
      w_mean_turn = feel;
    } else if (circling) {
      turn_w_sum += w + gust;
      ++turn_samples;
      const bool full_turn = turned_rad >= 2.0 * M_PI;
      if (full_turn) {
        turn_gain_m = z - turn_start_z;
        w_mean_turn = turn_w_sum / static_cast<double>(turn_samples);
        const double turn_time = static_cast<double>(turn_samples) * dt;
        turned_rad = 0.0;
        turn_start_z = z;
        turn_w_sum = 0.0;
        turn_samples = 0;
        ++turns;
        weak_turns = turn_gain_m / turn_time < pilot.exit_climb_m_s ? weak_turns + 1 : 0;
        const bool done = pilot.blind ? turns >= blind_turns : turns >= pilot.trial_turns && weak_turns >= 2;
        if (done || z >= pilot.ceiling_m) {
          circling = false;
          since_exit_s = 0.0;
          if (pilot.blind) {  // the next glide and circle, drawn now: nothing of the air in them
            blind_glide_s = -pilot.blind_glide_mean_s * std::log(1.0 - rng.uniform01());
            blind_turns = static_cast<unsigned>(rng.uniform(pilot.blind_turns_min, pilot.blind_turns_max + 1.0));
          }
        }
      }
    }
    // Fly the step.
    if (circling) {
      // (The speed and bank of the circle, also on the step it rolled in.)
      const double vc = type.circling_m_s;
      const double r = physics::turn_radius_m(vc, type.circling_bank_rad);
      const double omega = vc / r;
      // On around the circle, whose centre moves with the air: over ground the glider goes at
      // its airspeed plus the wind (the angle is taken about the centre before it moves).
      const double ang = std::atan2(x - cx, y - cy) + omega * dt;
      // Seat of the pants: where the lift is better than the turn's mean, move the circle
      // that way (toward the glider's side of it).
      const double excess = (w + gust) - w_mean_turn;
      if (excess > 0.0 && !pilot.blind) {
        const double dx = x - cx, dy = y - cy, d = std::hypot(dx, dy);
        if (d > 0) {
          const double shift = std::min(d, pilot.centring_gain * excess * dt);
          cx += dx / d * shift;
          cy += dy / d * shift;
        }
      }
      cx += f.wind_east_m_s * dt;
      cy += f.wind_north_m_s * dt;
      x = cx + r * std::sin(ang);
      y = cy + r * std::cos(ang);
      heading = wrap_2pi(ang + M_PI / 2);
      turned_rad += omega * dt;
    } else {
      x += (v * std::sin(heading) + f.wind_east_m_s) * dt;
      y += (v * std::cos(heading) + f.wind_north_m_s) * dt;
      leg_done_m += v * dt;
      if (leg_done_m >= pilot.leg_m || std::abs(x) > half_width || std::abs(y) > half_width) {
        // A new leg: a random heading, back toward the field's middle when near its edge.
        leg_done_m = 0.0;
        heading = std::abs(x) > 0.8 * half_width || std::abs(y) > 0.8 * half_width
                      ? wrap_2pi(std::atan2(-x, -y) + rng.uniform(-0.5, 0.5))
                      : rng.uniform(0.0, 2.0 * M_PI);
      }
    }
    z += climb * dt;
  }
  return f;
}

std::vector<Episode> circling_episodes(const SimulatedFlight& f) {
  std::vector<Episode> out;
  for (std::size_t i = 0; i < f.steps.size();) {
    if (!f.steps[i].circling) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < f.steps.size() && f.steps[j + 1].circling) ++j;
    out.push_back({i, j});
    i = j + 1;
  }
  return out;
}

std::vector<detection::Observation> autopilot_observations(const experiment::ExperimentSpec& spec, const SimulatedFlight& f,
                                                           double interval_s, std::uint64_t seed) {
  Rng rng(derive_seed(seed, name_key("autopilot sensors")));
  const auto every = std::max<std::size_t>(1, static_cast<std::size_t>(std::llround(interval_s / f.step_s)));
  std::vector<detection::Observation> out;
  out.reserve(f.steps.size() / every + 1);
  for (std::size_t k = 0; k < f.steps.size(); k += every) {
    const auto& s = f.steps[k];
    detection::Observation o;
    o.t_s = s.t_s;
    o.x_m = s.x_m;
    o.y_m = s.y_m;
    o.z_m = s.z_m;
    o.m.airspeed_m_s = s.airspeed_m_s + spec.noise.airspeed_m_s * rng.normal();
    o.m.vertical_speed_m_s = s.climb_m_s + spec.noise.vertical_speed_m_s * rng.normal();
    o.m.ground_speed_m_s = std::hypot(s.ground_east_m_s, s.ground_north_m_s) + spec.noise.ground_speed_m_s * rng.normal();
    o.m.horizontal_airspeed_m_s = o.m.airspeed_m_s;
    o.m.alpha_rad = o.m.lift_to_drag = o.m.glide_angle_rad = o.m.flight_path_angle_rad = detection::kNotMeasured;
    o.te_compensated = true;
    o.wind_east_m_s = f.wind_east_m_s;
    o.wind_north_m_s = f.wind_north_m_s;
    if (!(o.m.airspeed_m_s > 0.0)) o.m.airspeed_m_s = 0.1;
    out.push_back(o);
  }
  return out;
}

}  // namespace updraft::simulation
