#pragma once
/// Simulated flights with truth: gliders of several types through an experiment's thermal
/// field (its live block: Allen, Gaussian or Gedeon thermals drifting with the wind, Dryden
/// gusts), flown by a pilot who feels the air and circles in lift as a good glider pilot
/// does, centring by the seat of the pants, and leaving when the climb fades or at cloud
/// base. Every step keeps the truth (the thermal's w at the glider, the gust). The flights
/// are then recorded as a logger or an autopilot would (flightlog/igc_writer.h, and
/// autopilot_observations below), so that a detector is scored on a simulated log exactly as
/// on a real one, and against the truth too. Pure: seeded, no clock, no I/O.

#include <cstdint>
#include <string>
#include <vector>

#include "detection/aircraft_class.h"
#include "detection/observation.h"
#include "detection/sink_polar.h"
#include "experiment/config.h"
#include "physics/thermals.h"

namespace updraft::simulation {

/// The glider types (detection/aircraft_class.h), here where the simulated flights use them.
using detection::free_flyers;
using detection::GliderType;
using detection::sailplanes;

/// The experiment's own aircraft as a glider type (detection::aircraft_type), and a type by
/// name with it as "uav" (detection::glider_type).
GliderType aircraft_type(const experiment::ExperimentSpec& spec);
GliderType glider_type(const std::string& name, const experiment::ExperimentSpec& spec);

/// How the simulated pilot flies. It feels the air (the true vertical air speed with the
/// gusts, low-passed), never sees the thermals' centres.
struct TruthPilot {
  double feel_tau_s = 3.0;         ///< the low pass on what it feels
  double enter_m_s = 1.2;          ///< it starts circling once it feels this much lift
  double exit_climb_m_s = 0.3;     ///< it leaves once two full turns in a row climbed less, on average
  unsigned trial_turns = 2;        ///< it gives a thermal this many turns to centre before judging it
  double centring_gain = 6.0;      ///< shifts its circle toward stronger lift (m per (m/s) per s)
  double ceiling_m = 1600.0;       ///< and at this height (cloud base)
  double floor_m = 100.0;          ///< the flight ends below this (it lands)
  double leg_m = 6000.0;           ///< course legs between turns onto a new heading
  double rearm_s = 30.0;           ///< after leaving a thermal it does not circle again for this long
  /// Speed to fly between thermals: faster in sinking air, as MacCready theory has a pilot do:
  /// the cruise speed times (1 + speed_gain x the sink it feels, m/s), within 0.95 ... 1.6 times
  /// it, eased toward over speed_tau_s; each flight's pilot takes a gain of its own, between
  /// speed_gain_min and speed_gain_max.
  double speed_gain_min = 0.1, speed_gain_max = 0.5;
  double speed_tau_s = 5.0;
  /// A blind pilot circles where and as long as it likes, not where it feels lift: glides of
  /// exponentially distributed length (mean blind_glide_mean_s), then blind_turns_min ...
  /// blind_turns_max turns, no centring. Its circling tells nothing of the air, so a detector
  /// trained on its flights cannot learn that turning means rising.
  bool blind = false;
  double blind_glide_mean_s = 240.0;
  unsigned blind_turns_min = 2, blind_turns_max = 6;
};

/// The pilot for a scenario: cloud base at 80 % of the convective layer (Allen's updrafts end
/// at its top), landing below 150 m.
TruthPilot scenario_pilot(const experiment::ExperimentSpec& spec);

/// One step of a simulated flight (the truth of it).
struct FlightStep {
  double t_s = 0.0;
  double x_m = 0.0, y_m = 0.0, z_m = 0.0;  ///< east, north, height
  double heading_rad = 0.0;                ///< through the air, clockwise from north
  double bank_rad = 0.0;
  double airspeed_m_s = 0.0;
  double ground_east_m_s = 0.0, ground_north_m_s = 0.0;
  double w_thermal_m_s = 0.0;              ///< the field's vertical air speed here (no gust)
  double gust_m_s = 0.0;                   ///< the Dryden gust
  double climb_m_s = 0.0;                  ///< dz/dt = w + gust - sink (steady: total energy)
  bool circling = false;
};

struct SimulatedFlight {
  explicit SimulatedFlight(GliderType t) : type(std::move(t)) {}
  std::string id;        ///< "<experiment>-g<k>-<type>"
  std::string competition_id = "SIM";  ///< what a logger records as the glider's (HFCID)
  GliderType type;
  double step_s = 0.0;
  double wind_east_m_s = 0.0, wind_north_m_s = 0.0;
  std::vector<FlightStep> steps;
};

/// The live block's field flown by one glider of `type` from (x, y) at the live block's start
/// altitude, for its duration at its step (ending early if it lands), seeded by `seed`.
SimulatedFlight simulate_flight(const experiment::ExperimentSpec& spec, const physics::ThermalField& field, const GliderType& type,
                                const TruthPilot& pilot, double x_m, double y_m, std::uint64_t seed);

/// Time-ordered circling episodes of a simulated flight (first and last step indices).
struct Episode {
  std::size_t first = 0, last = 0;
  double gain_m(const SimulatedFlight& f) const;
  double duration_s(const SimulatedFlight& f) const;
};
std::vector<Episode> circling_episodes(const SimulatedFlight& f);

/// What an autopilot measures along the flight, every `interval_s`: position, height, true
/// airspeed and a total-energy variometer with the experiment's sensor noise (airspeed and
/// vertical speed), the wind known; other inputs not measured (NaN).
std::vector<detection::Observation> autopilot_observations(const experiment::ExperimentSpec& spec, const SimulatedFlight& f,
                                                           double interval_s, std::uint64_t seed);

}  // namespace updraft::simulation
