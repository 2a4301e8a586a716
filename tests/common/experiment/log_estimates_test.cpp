// The wind and the sink polar that flightlog::read_flight estimates from a log without TAS,
// checked on simulated logs where the truth is known: gliders of each class through the
// cross-country scenario's thermals (Allen updrafts drifting in its 4 m/s east wind, with their
// environmental sink between them), some with a polar far from their class's typical one,
// recorded without TAS every 1 and 5 s.
#include <gtest/gtest.h>

#include <cmath>

#include "simulation/live.h"
#include "simulation/simulate.h"
#include "simulation/simulated_log.h"
#include "flightlog/reading.h"
#include "util/units.h"

using namespace updraft;
using namespace updraft::experiment;
using namespace updraft::simulation;

namespace {

const ExperimentSpec& two_hour_xc() {
  static const ExperimentSpec spec = [] {
    auto s = load_experiment(UPDRAFT_SOURCE_DIR "/deploy/experiments/scenario-xc.textproto");
    s.proto.mutable_live()->set_duration_s(7200);
    // From near cloud base: the slower and poorer gliders reach a thermal before they land.
    s.proto.mutable_live()->set_start_altitude_m(1800);
    return s;
  }();
  return spec;
}

struct Case {
  std::string type;
  double sink_factor;  ///< the glider's polar is its type's times this (a heavier or older wing)
  unsigned interval_s;
  std::uint64_t seed;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.type << " x" << c.sink_factor << " " << c.interval_s << " s, seed " << c.seed; }

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string s = info.param.type + "_x" + std::to_string(static_cast<int>(std::lround(100 * info.param.sink_factor))) + "_" +
                  std::to_string(info.param.interval_s) + "s";
  for (auto& c : s)
    if (c == '-') c = '_';
  return s;
}

class LogEstimates : public ::testing::TestWithParam<Case> {};

TEST_P(LogEstimates, WindAndPolarComeWithinTheirStatedErrorsOfTheTruth) {
  // GIVEN a glider flown through the field, logged without TAS
  const auto& c = GetParam();
  const auto& spec = two_hour_xc();
  const auto field = make_thermal_field(spec);
  auto type = glider_type(c.type, spec);
  type.polar = type.polar.scaled(c.sink_factor);
  // (The first flight from this seed on that circled in five thermals or more: a glider that
  // lands before it finds one has no circles to find the wind from.)
  std::uint64_t seed = c.seed;
  auto flight = simulate_flight(spec, field, type, scenario_pilot(spec), 0.0, 0.0, seed);
  while (circling_episodes(flight).size() < 5 && seed < c.seed + 20)
    flight = simulate_flight(spec, field, type, scenario_pilot(spec), 0.0, 0.0, ++seed);
  ASSERT_GE(circling_episodes(flight).size(), 5u);
  LoggerOptions lo;
  lo.interval_s = c.interval_s;
  lo.tas = false;
  const auto log = record_igc(flight, lo, seed + 1);
  // WHEN the log is read as a real one
  const auto r = flightlog::read_flight(log);
  // THEN the wind from the circles is within 0.5 m/s of the true wind
  ASSERT_GE(r.wind.circles().size(), 3u);
  const auto w = r.wind.overall();
  EXPECT_LT(std::hypot(w.east_m_s - flight.wind_east_m_s, w.north_m_s - flight.wind_north_m_s), 0.5)
      << w.east_m_s << ", " << w.north_m_s;
  // and every observation carries it
  for (const auto& o : r.track.observations) ASSERT_TRUE(std::isfinite(o.wind_east_m_s));
  // and the polar from the glides is within 0.2 m/s of the true sink where the glider glided
  // (the middle of its straight speeds), though the class's typical polar may be off by more:
  // what it reads is the glider's sink and the air's between thermals (Allen's environmental
  // sink, and the thermals' edges it glides through).
  ASSERT_TRUE(r.polar.estimated) << r.polar.note;
  double sum = 0.0, n = 0.0;
  for (const auto& s : flight.steps)
    if (!s.circling) { sum += s.airspeed_m_s; n += 1.0; }
  const double v = sum / n;
  const double truth = type.polar.sink_m_s(v);
  const double estimate = r.polar.polar.sink_m_s(v);
  EXPECT_NEAR(estimate, truth, 0.2) << "at " << m_s_to_kmh(v) << " km/h; " << r.polar.note;
  // and where the class's polar is off the glider's, the estimate is nearer the truth
  const double by_class = detection::class_profile(r.aircraft.aircraft_class).polar().sink_m_s(v);
  if (std::abs(by_class - truth) > 0.2) {
    EXPECT_LT(std::abs(estimate - truth), std::abs(by_class - truth) - 0.1) << r.polar.note;
  }
  std::printf("%s x%.2f %us: %zu circles, wind error %.2f m/s; sink at %.0f km/h %.2f (true %.2f, class %.2f)\n", c.type.c_str(),
              c.sink_factor, c.interval_s, r.wind.circles().size(),
              std::hypot(w.east_m_s - flight.wind_east_m_s, w.north_m_s - flight.wind_north_m_s), m_s_to_kmh(v), estimate, truth,
              by_class);
}

INSTANTIATE_TEST_SUITE_P(Classes, LogEstimates,
                         ::testing::Values(Case{"paraglider", 1.0, 1, 3}, Case{"paraglider", 1.0, 5, 3},
                                           Case{"paraglider", 1.25, 1, 21}, Case{"paraglider", 0.8, 5, 22},
                                           Case{"hang-glider", 1.0, 1, 4}, Case{"hang-glider", 1.25, 5, 12},
                                           Case{"discus-2b", 1.0, 1, 5}, Case{"ka-8", 1.0, 4, 6}),
                         case_name);

}  // namespace
