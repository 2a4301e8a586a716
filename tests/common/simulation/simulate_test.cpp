// Simulated flights with truth, and the logs a recorder writes of them.
#include "simulation/simulate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "simulation/flight_set.h"
#include "simulation/flight_truth.h"
#include "simulation/live.h"
#include "simulation/simulated_log.h"
#include "flightlog/igc_writer.h"
#include "flightlog/reading.h"
#include "support/subprocess.h"
#include "util/error.h"

#include <fstream>
#include <map>
#include <set>

using namespace updraft;
using namespace updraft::experiment;
using namespace updraft::simulation;

namespace {

const ExperimentSpec& xc() {
  static const ExperimentSpec spec = load_experiment(UPDRAFT_SOURCE_DIR "/deploy/experiments/scenario-xc.textproto");
  return spec;
}

/// A 40-minute flight of a Discus through the scenario's field.
const SimulatedFlight& discus_flight() {
  static const SimulatedFlight f = [] {
    ExperimentSpec spec = xc();
    spec.proto.mutable_live()->set_duration_s(2400);
    const auto field = make_thermal_field(spec);
    auto flight = simulate_flight(spec, field, sailplanes().front(), scenario_pilot(spec), 0.0, 0.0, 7);
    flight.id = "test-g1-discus-2b";
    return flight;
  }();
  return f;
}

}  // namespace

TEST(Simulate, TheGliderCirclesInLiftAndClimbsThere) {
  const auto& f = discus_flight();
  ASSERT_GT(f.steps.size(), 1000u);
  const auto episodes = circling_episodes(f);
  ASSERT_GE(episodes.size(), 2u) << "a 40 minute flight on a good day circles in some thermals";
  double circling_climb = 0, circling_s = 0, straight_climb = 0, straight_s = 0, lift_when_circling = 0;
  for (const auto& s : f.steps) {
    (s.circling ? circling_climb : straight_climb) += s.climb_m_s * f.step_s;
    (s.circling ? circling_s : straight_s) += f.step_s;
    if (s.circling) lift_when_circling += s.w_thermal_m_s * f.step_s;
  }
  EXPECT_GT(circling_climb / circling_s, 0.3) << "it climbs while circling";
  EXPECT_LT(straight_climb / straight_s, 0.0) << "and sinks between thermals";
  EXPECT_GT(lift_when_circling / circling_s, 1.0) << "it circles where the air rises";
  // Its climbs are real: each episode of a minute or more gained height.
  for (const auto& e : episodes)
    if (e.duration_s(f) >= 60) {
      EXPECT_GT(e.gain_m(f), 0.0) << "episode at " << f.steps[e.first].t_s << " s";
    }
}

TEST(Simulate, TheSameSeedGivesTheSameFlight) {
  ExperimentSpec spec = xc();
  spec.proto.mutable_live()->set_duration_s(300);
  const auto field = make_thermal_field(spec);
  const auto a = simulate_flight(spec, field, sailplanes()[1], scenario_pilot(spec), 100, 200, 3);
  const auto b = simulate_flight(spec, field, sailplanes()[1], scenario_pilot(spec), 100, 200, 3);
  const auto c = simulate_flight(spec, field, sailplanes()[1], scenario_pilot(spec), 100, 200, 4);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  EXPECT_EQ(a.steps.back().z_m, b.steps.back().z_m);
  EXPECT_NE(a.steps.back().z_m, c.steps.back().z_m);
}

class IgcLog : public ::testing::TestWithParam<std::tuple<int, bool>> {};

TEST_P(IgcLog, WrittenAndReadBackIsTheSameFlightFixForFix) {
  const auto [interval, tas] = GetParam();
  LoggerOptions o;
  o.interval_s = interval;
  o.tas = tas;
  const auto log = record_igc(discus_flight(), o, 11);
  ASSERT_EQ(log.fixes.size(), (discus_flight().steps.size() - 1) / static_cast<std::size_t>(interval / 0.2 + 0.5) + 1);
  const std::string text = flightlog::igc_text(log);
  const auto back = flightlog::parse_igc(text, "sim.igc");
  EXPECT_EQ(back.year, log.year);
  EXPECT_EQ(back.day, log.day);
  EXPECT_EQ(back.glider_type, "discus-2b");
  ASSERT_EQ(back.extensions.size(), log.extensions.size());
  ASSERT_EQ(back.fixes.size(), log.fixes.size());
  for (std::size_t i = 0; i < log.fixes.size(); ++i) {
    const auto& a = log.fixes[i];
    const auto& b = back.fixes[i];
    ASSERT_EQ(b.utc_us, a.utc_us) << i;
    ASSERT_EQ(b.latitude_deg, a.latitude_deg) << i;
    ASSERT_EQ(b.longitude_deg, a.longitude_deg) << i;
    ASSERT_EQ(b.pressure_altitude_m, a.pressure_altitude_m) << i;
    ASSERT_EQ(b.gnss_altitude_m, a.gnss_altitude_m) << i;
    ASSERT_EQ(b.extensions, a.extensions) << i;
  }
  // What the reader makes of it: it finds the LX units from the fixes, and they decode to the
  // truth's speeds.
  if (tas) {
    const auto reading = flightlog::read_flight(back);
    const std::map<std::string, std::string> lx{{"TAS", "0.01 km/h"}, {"GSP", "0.01 km/h"}, {"VAT", "0.01 m/s"}, {"TRT", "deg"}};
    ASSERT_EQ(reading.extensions.size(), lx.size());
    for (const auto& u : reading.extensions) {
      EXPECT_TRUE(u.used) << u.note;
      EXPECT_EQ(u.unit, lx.at(u.code)) << u.note;
    }
    const auto& o = reading.track.observations[10];
    const auto& truth = discus_flight().steps[static_cast<std::size_t>(std::lround(o.t_s / 0.2))];
    EXPECT_NEAR(o.m.airspeed_m_s, truth.airspeed_m_s, 1.5);
    EXPECT_NEAR(o.m.vertical_speed_m_s, truth.climb_m_s, 1.5);
  }
}

INSTANTIATE_TEST_SUITE_P(Intervals, IgcLog,
                         ::testing::Combine(::testing::Values(1, 2, 4, 8), ::testing::Values(true, false)));

TEST(Simulate, TheClimbsFoundInTheLogAreTheOnesTheGliderCircledIn) {
  // GIVEN the flight's log at 2 s without TAS (climb from the altitudes alone) and its truth
  LoggerOptions o;
  o.interval_s = 2;
  o.tas = false;
  const auto& f = discus_flight();
  const auto log = record_igc(f, o, 5);
  const auto truth_text = truth_json(f, log, make_thermal_field([] {
                                       ExperimentSpec s = xc();
                                       s.proto.mutable_live()->set_duration_s(2400);
                                       return s;
                                     }()),
                                     o)
                              .dump();
  updraft::test::TempDir tmp;
  std::ofstream(tmp.path() + "/t.truth.json") << truth_text;
  const auto truth = read_truth(tmp.path() + "/t.truth.json");
  ASSERT_EQ(truth.t_s.size(), log.fixes.size());
  // WHEN the climbs are found as on a real log
  const auto track = flightlog::read_flight(log).track;
  const auto climbs = flightlog::find_climbs(track);
  const auto m = match_climbs(truth, climbs);
  // THEN every climb the glider circled in is found, and nothing else
  ASSERT_GE(m.circled, 2u);
  EXPECT_EQ(m.found, m.circled);
  EXPECT_EQ(m.spurious, 0u);
}

TEST(FlightTruth, ABrokenTruthFileNamesTheFileAndTheField) {
  updraft::test::TempDir tmp;
  const std::string path = tmp.path() + "/x.truth.json";
  std::ofstream(path) << R"({"interval_s": 1, "tas": true, "glider_type": "x", "fixes": {"t_s": [0, 1], "w_m_s": [0], "z_m": [1, 2], "circling": [false, false]}})";
  EXPECT_THAT([&] { read_truth(path); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr(path + ": fixes: t_s, w_m_s, z_m and circling must have one entry per fix")));
  std::ofstream(path) << R"({"interval_s": 1})";
  EXPECT_THAT([&] { read_truth(path); }, ::testing::ThrowsMessage<InputError>(::testing::HasSubstr(path + ": tas: missing")));
}

TEST(RecordedFlights, ALogsDetectorsRunWithThePolarItsReaderEstimatesFromItsGlidesAsUpdraftFlightRunsThem) {
  // GIVEN paraglider logs of scenario-xc's day, as the learned detector's training and the
  // benchmark record them
  const auto scenario = load_experiment(UPDRAFT_SOURCE_DIR "/deploy/experiments/scenario-xc.textproto");
  config::LearnedSource src;
  src.set_igc(true);
  src.add_glider_type("paraglider");
  src.add_fix_interval_s(1);
  src.set_tas_fraction(0.0);
  src.set_turbulence_sigma_max_m_s(0.6);
  src.set_vario_noise_max_m_s(0.3);
  const auto own = glider_type("paraglider", scenario).polar;  // the class's typical polar
  std::set<long> offsets_mm_s;
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    const auto r = record_flight(scenario, src, 0, seed, 0.1);
    // THEN its polar is the reader's estimate: the class's polar moved up or down, by one
    // offset at every airspeed, to the log's own glides (flightlog/polar_fit.h), by no more
    // than wings of a class differ; not the glider's own polar scaled by the polar error,
    // which the autopilot sources keep
    const double offset = r.polar.sink_m_s(8.0) - own.sink_m_s(8.0);
    for (double v : {9.0, 11.0, 14.0}) EXPECT_NEAR(r.polar.sink_m_s(v) - own.sink_m_s(v), offset, 1e-9) << "seed " << seed;
    EXPECT_LE(std::abs(offset), flightlog::PolarFitOptions{}.max_offset_m_s + 1e-9);
    offsets_mm_s.insert(std::lround(1000 * offset));
  }
  // ... estimated log by log
  EXPECT_GT(offsets_mm_s.size(), 1u);
}
