#include "simulation/flight_set.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

#include "simulation/live.h"
#include "simulation/simulate.h"
#include "simulation/simulated_log.h"
#include "flightlog/reading.h"
#include "util/rng.h"

namespace updraft::simulation {

double RecordedFlight::hours() const {
  return observations.size() > 1 ? (observations.back().t_s - observations.front().t_s) / 3600.0 : 0.0;
}

RecordedFlight record_flight(const experiment::ExperimentSpec& scenario, const config::LearnedSource& src, std::size_t i,
                             std::uint64_t seed, double polar_error) {
  std::vector<GliderType> types;
  for (const auto& t : src.glider_type()) types.push_back(glider_type(t, scenario));
  if (types.empty()) types = src.igc() ? sailplanes() : std::vector<GliderType>{aircraft_type(scenario)};
  std::vector<double> intervals(src.fix_interval_s().begin(), src.fix_interval_s().end());
  if (intervals.empty()) intervals = src.igc() ? std::vector<double>{1, 2, 4, 8} : std::vector<double>{scenario.proto.live().step_s()};
  const auto& type = types[i % types.size()];
  const double interval = intervals[(i / types.size()) % intervals.size()];
  Rng rng(derive_seed(seed, name_key("flight setup")));
  const double half = 0.5 * scenario.proto.live().field_half_width_m();
  const double x = rng.uniform(-half, half), y = rng.uniform(-half, half);
  const bool tas = rng.uniform01() < src.tas_fraction();
  const double polar_factor = 1.0 + polar_error * rng.uniform(-1.0, 1.0);
  // This flight's air and vario: somewhere between the scenario's and the roughest asked for.
  experiment::ExperimentSpec air = scenario;
  const double sigma0 = scenario.proto.live().turbulence_sigma_m_s();
  air.proto.mutable_live()->set_turbulence_sigma_m_s(rng.uniform(sigma0, src.turbulence_sigma_max_m_s()));
  const double vario_sd = rng.uniform(0.1, src.vario_noise_max_m_s());
  // (Drawn only where asked: sets without it fly as they did.)
  const bool slow_swing = type.circling_m_s > 15.0;  // a sailplane's phugoid, else a pendulum
  const double swing_m_s = src.swing_max_m_s() > 0.0 ? rng.uniform(0.0, src.swing_max_m_s()) : 0.0;
  const double swing_period_s = src.swing_max_m_s() > 0.0 ? (slow_swing ? rng.uniform(15.0, 30.0) : rng.uniform(4.0, 7.0)) : 6.0;
  // Its own field: thermals no other flight of any set flies through.
  const auto field = make_thermal_field(scenario, derive_seed(seed, name_key("field")));
  TruthPilot pilot = scenario_pilot(scenario);
  pilot.blind = src.blind_pilot();
  const auto flight = simulate_flight(air, field, type, pilot, x, y, seed);
  RecordedFlight r{{}, {}, type.polar.scaled(polar_factor), type.name, interval, src.igc() && tas};
  if (src.igc()) {
    LoggerOptions lo;
    lo.interval_s = interval;
    lo.tas = tas;
    lo.vario_sd_m_s = vario_sd;
    lo.swing_m_s = swing_m_s;
    lo.swing_period_s = swing_period_s;
    // Read as `updraft flight` reads a log given no polar, polar included: the class's polar
    // moved to the log's own straight glides (flightlog/polar_fit.h). The detectors then
    // learn and are judged on netto with the error a log's own estimate has (which takes in
    // the air between thermals), as they run on a real log, rather than on the glider's own
    // polar off by a share.
    auto reading = flightlog::read_flight(record_igc(flight, lo, derive_seed(seed, name_key("logger"))));
    r.observations = std::move(reading.track.observations);
    r.polar = reading.polar.polar;
  } else {
    r.observations = autopilot_observations(scenario, flight, interval, derive_seed(seed, name_key("autopilot")));
  }
  r.w_true_m_s.reserve(r.observations.size());
  for (const auto& o : r.observations) {
    const auto k = std::min(flight.steps.size() - 1, static_cast<std::size_t>(std::llround(o.t_s / flight.step_s)));
    r.w_true_m_s.push_back(flight.steps[k].w_thermal_m_s);
  }
  return r;
}

std::vector<RecordedFlight> record_flights(const experiment::ExperimentSpec& scenario, const config::LearnedSource& source,
                                           std::size_t count, std::uint64_t seed, double polar_error, unsigned threads) {
  std::vector<std::optional<RecordedFlight>> slots(count);
  const unsigned n = std::max(1u, std::min<unsigned>(threads ? threads : std::thread::hardware_concurrency(),
                                                     static_cast<unsigned>(std::max<std::size_t>(1, count))));
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  std::vector<std::thread> pool;
  for (unsigned w = 0; w < n; ++w) {
    pool.emplace_back([&] {
      try {
        for (std::size_t i; (i = next.fetch_add(1)) < count;)
          slots[i] = record_flight(scenario, source, i, derive_seed(seed, i), polar_error);
      } catch (...) {
        std::lock_guard lock(failure_mutex);
        failure = std::current_exception();
      }
    });
  }
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  std::vector<RecordedFlight> out;
  out.reserve(count);
  for (auto& s : slots) out.push_back(std::move(*s));
  return out;
}

}  // namespace updraft::simulation
