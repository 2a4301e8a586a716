#include "simulation/compare.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "experiment/config.h"

using namespace updraft;
using namespace updraft::experiment;
using namespace updraft::simulation;

namespace {

/// The quick preset's aircraft and training, with a live block written here.
ExperimentSpec scenario(const std::string& live_block) {
  std::ifstream in(UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  s = s.substr(0, s.find("live {"));  // drop the preset's own live block
  return parse_experiment(s + live_block, "scenario", UPDRAFT_SOURCE_DIR "/deploy/experiments");
}

CompareOptions options_for(bool closed_loop) {
  CompareOptions o;
  o.gliders = 2;
  o.alpha_rad = 0.05;
  o.methods = {detection::Method::kNetto, detection::Method::kEkf, detection::Method::kLocator};
  o.closed_loop = closed_loop;
  return o;
}

// One strong Gaussian thermal 300 m ahead on the route, still air elsewhere, ideal sensors.
const char* kOneThermal = R"(
live {
  thermal_model: GAUSSIAN
  thermal { x_m: 300 y_m: 0 strength: 2.5 radius: 60 }
  start_altitude_m: 300
  step_s: 0.1
  duration_s: 600
  route { heading_deg: 90 length_m: 3000 }
  core_threshold_m_s: 1.0
  glider_spacing_m: 0
  closed_loop: true
  circling_bank_deg: 30
}
)";

}  // namespace

TEST(Compare, OpenLoopEveryMethodSeesTheSameThermal) {
  const auto spec = scenario(kOneThermal);
  const auto polar = detection::SinkPolar::from_aircraft(spec.aircraft);
  const auto c = compare_detectors(spec, polar, options_for(false));
  ASSERT_EQ(c.methods.size(), 3u);
  for (const auto& m : c.methods) {
    // Both gliders fly straight through the thermal's core once: 2 encounters, none missed.
    EXPECT_EQ(m.flights, 2u) << m.method;
    EXPECT_EQ(m.encounters, 2u) << m.method;
    EXPECT_EQ(m.missed, 0u) << m.method;
    EXPECT_LT(m.mean_delay_s, 5.0) << m.method;
    EXPECT_FALSE(std::isfinite(m.altitude_gain_m_per_h)) << m.method;  // not in open loop
  }
  EXPECT_EQ(c.methods[0].false_alarms_per_hour, 0.0);  // netto with ideal sensors in still air
  // The same flight: the traces' paths agree across methods, only the verdicts differ.
  EXPECT_EQ(c.first_flight[0].x_m, c.first_flight[1].x_m);
  EXPECT_EQ(c.first_flight[0].z_m, c.first_flight[2].z_m);
  EXPECT_GT(c.methods[1].estimates, 0u);  // the EKF triggered and estimated
}

TEST(Compare, ClosedLoopCirclingInTheThermalBeatsGlidingOn) {
  const auto spec = scenario(kOneThermal);
  const auto polar = detection::SinkPolar::from_aircraft(spec.aircraft);
  const auto c = compare_detectors(spec, polar, options_for(true));
  // Straight glide loses its sink rate; a glider that circles in a 2.5 m/s thermal climbs.
  EXPECT_LT(c.straight_glide_gain_m_per_h, 0.0);
  const auto& netto = c.methods[0];
  EXPECT_GT(netto.altitude_gain_m_per_h, 0.0);
  EXPECT_GT(netto.circling_fraction, 0.5);
  const auto& ekf = c.methods[1];
  EXPECT_GT(ekf.altitude_gain_m_per_h, c.straight_glide_gain_m_per_h);
  // Circling in the thermal it estimates, the EKF finds its centre.
  EXPECT_GT(ekf.estimates_near, 100u);
  EXPECT_LT(ekf.median_centre_error_m, 30.0);
  EXPECT_GT(ekf.mean_nees, 0.0);  // a quadratic form of a positive-definite covariance
  // Deterministic: the same seeds give the same numbers.
  const auto again = compare_detectors(spec, polar, options_for(true));
  EXPECT_EQ(again.methods[1].altitude_gain_m_per_h, ekf.altitude_gain_m_per_h);
  EXPECT_EQ(again.methods[1].median_centre_error_m, ekf.median_centre_error_m);
}

TEST(Compare, InWindTheCentresDriftAndTheEstimatesFollow) {
  // GIVEN the same thermal drifting east at 3 m/s with the wind
  std::string windy = kOneThermal;
  windy.replace(windy.find("closed_loop: true"), 17, "wind_east_m_s: 3 closed_loop: true");
  const auto spec = scenario(windy);
  const auto polar = detection::SinkPolar::from_aircraft(spec.aircraft);
  const auto c = compare_detectors(spec, polar, options_for(true));
  // THEN circling gliders that move their circle with the estimates climb in it, and the
  // estimates stay on the drifting centre
  for (std::size_t m : {1u, 2u}) {  // ekf, locator
    EXPECT_GT(c.methods[m].altitude_gain_m_per_h, 0.0) << c.methods[m].method;
    EXPECT_GT(c.methods[m].estimates_near, 100u) << c.methods[m].method;
  }
  EXPECT_LT(c.methods[1].median_centre_error_m, 30.0);  // the EKF: on the centre
  // The locator's centroid stays inside the small circles this aircraft flies (a few
  // metres across), so it finds the thermal's lift, not its centre: within two radii.
  EXPECT_LT(c.methods[2].median_centre_error_m, 120.0);
}

TEST(Compare, NoiseAndGustsCostTheNettoVariometerFalseAlarms) {
  std::string noisy = kOneThermal;
  noisy.replace(noisy.find("closed_loop: true"), 17, "turbulence_sigma_m_s: 0.5 closed_loop: false");
  const auto calm = scenario(kOneThermal);
  const auto gusty = scenario(noisy);
  const auto polar = detection::SinkPolar::from_aircraft(calm.aircraft);
  const auto a = compare_detectors(calm, polar, options_for(false));
  const auto b = compare_detectors(gusty, polar, options_for(false));
  EXPECT_EQ(a.methods[0].false_alarms_per_hour, 0.0);
  EXPECT_GT(b.methods[0].false_alarms_per_hour, 0.0);  // gusts above 0.5 m/s read as lift
}

TEST(Compare, TheEkfsNoisesAreTriedOnTheSameFlightsAndTheMostConsistentNamed) {
  // GIVEN the one-thermal scenario and three settings of the EKF's noises, ArduPilot's first
  const auto spec = scenario(kOneThermal);
  const auto polar = detection::SinkPolar::from_aircraft(spec.aircraft);
  const std::vector<EkfNoise> grid{{}, {0.001, 0.03, 0.45, 2500.0}, {0.001, 3.0, 2.0, 2500.0}};
  // WHEN each flies the scenario
  const auto tuned = tune_ekf(spec, polar, options_for(false), grid);
  // THEN the first is the EKF of the comparison itself, to the bit, open and closed loop
  ASSERT_EQ(tuned.size(), 3u);
  const auto open = compare_detectors(spec, polar, options_for(false));
  const auto closed = compare_detectors(spec, polar, options_for(true));
  EXPECT_EQ(tuned[0].open_loop.mean_nees, open.methods[1].mean_nees);
  ASSERT_TRUE(tuned[0].closed_loop);
  EXPECT_EQ(tuned[0].closed_loop->altitude_gain_m_per_h, closed.methods[1].altitude_gain_m_per_h);
  // ... and the noises change what the filter believes: a vaguer first guess and far more
  // noise make it less sure of the centre (a smaller NEES)
  for (const auto& t : tuned) EXPECT_GT(t.open_loop.mean_nees, 0.0);
  EXPECT_LT(tuned[2].open_loop.mean_nees, tuned[0].open_loop.mean_nees);
  // The most consistent is the one whose NEES is nearest 2 by ratio.
  std::size_t nearest = 0;
  for (std::size_t i = 1; i < tuned.size(); ++i)
    if (std::abs(std::log(tuned[i].open_loop.mean_nees / 2)) < std::abs(std::log(tuned[nearest].open_loop.mean_nees / 2)))
      nearest = i;
  EXPECT_EQ(most_consistent(tuned), nearest);
  // A setting that made no estimate (NaN) is never the most consistent; nothing, no answer.
  std::vector<EkfTuning> none(2);
  none[1].open_loop.mean_nees = 8.0;
  EXPECT_EQ(most_consistent(none), 1u);
  EXPECT_EQ(most_consistent({}), std::nullopt);
}
