#include "physics/glide.h"

#include <gtest/gtest.h>

#include "physics/sensors.h"
#include "support/aircraft.h"
#include "util/units.h"

using namespace updraft;
using namespace updraft::physics;


TEST(SteadyGlide, EquationsOneToThreeByHand) {
  // GIVEN m = 1 kg, S = 0.5 m^2, CL = 0.5, CD = 0.025 at sea level, w = 0.7 m/s, head wind 2 m/s
  const auto ac = updraft::test::k20_aircraft();
  const auto s = steady_glide(ac, 0.0, {0.7, -2.0}, 0.0);
  // THEN theta = atan(0.05); V = sqrt(2 m g cos theta / (rho S CL)); V_H = V cos theta;
  // V_s = V sin theta; V_Y = w - V_s; V_G = V_H + wind; gamma = atan2(V_Y, V_G)
  // (values worked out separately from those formulas).
  EXPECT_NEAR(s.lift_to_drag, 20.0, 1e-12);
  EXPECT_NEAR(s.glide_angle_rad, 0.0499583957, 1e-9);
  EXPECT_NEAR(s.airspeed_m_s, 7.9977199298, 1e-9);
  EXPECT_NEAR(s.horizontal_airspeed_m_s, 7.9877414856, 1e-9);
  EXPECT_NEAR(s.sink_rate_m_s, 0.3993870743, 1e-9);
  EXPECT_NEAR(s.vertical_speed_m_s, 0.3006129257, 1e-9);
  EXPECT_NEAR(s.ground_speed_m_s, 5.9877414856, 1e-9);
  EXPECT_NEAR(s.flight_path_angle_rad, 0.0501626099, 1e-9);
  // Re = rho V c / mu = 1.225 * 7.99772 * 0.2 / 1.78930e-5
  EXPECT_NEAR(s.reynolds_number, 109509.0, 1.0);
}

TEST(SteadyGlide, VerticalAirOnlyMovesTheVerticalSpeed) {
  const auto ac = updraft::test::k20_aircraft();
  const auto still = steady_glide(ac, 0.0, {0.0, 0.0}, 0.0);
  const auto lifted = steady_glide(ac, 0.0, {1.5, 0.0}, 0.0);
  EXPECT_DOUBLE_EQ(lifted.airspeed_m_s, still.airspeed_m_s);
  EXPECT_DOUBLE_EQ(lifted.vertical_speed_m_s - still.vertical_speed_m_s, 1.5);
  EXPECT_LT(still.vertical_speed_m_s, 0.0);
}

TEST(SteadyGlide, NoLiftNoGlide) {
  PolarTable t;
  t.alpha_rad = {-0.1, 0.0, 0.1};
  t.lift_coefficient = {-0.2, 0.0, 0.2};
  t.drag_coefficient = {0.02, 0.02, 0.02};
  const Aircraft ac{"t", 1.0, 0.5, 0.2, 2.0, 0.0, Polar(t)};
  EXPECT_THROW(steady_glide(ac, -0.05, {}, 0.0), std::domain_error);
}

TEST(SteadyGlide, WingIncidenceShiftsThePolar) {
  PolarTable t;
  t.alpha_rad = {deg_to_rad(-4), 0.0, deg_to_rad(4)};
  t.lift_coefficient = {0.1, 0.5, 0.9};
  t.drag_coefficient = {0.02, 0.02, 0.03};
  const Aircraft ac{"t", 1.0, 0.5, 0.2, 2.0, deg_to_rad(-2.0), Polar(t)};
  // Aircraft alpha 2 deg is wing alpha 0 deg.
  EXPECT_NEAR(ac.lift_coefficient(deg_to_rad(2.0)), 0.5, 1e-12);
  EXPECT_NEAR(rad_to_deg(ac.max_alpha_rad()), 6.0, 1e-12);
}

TEST(Sensors, IdealSensorsReportTheTruth) {
  const auto ac = updraft::test::k20_aircraft();
  const auto truth = steady_glide(ac, 0.0, {0.7, -2.0}, 0.0);
  Rng rng(1);
  const auto m = SensorModel(ac, {}).measure(truth, rng);
  EXPECT_DOUBLE_EQ(m.airspeed_m_s, truth.airspeed_m_s);
  EXPECT_DOUBLE_EQ(m.vertical_speed_m_s, truth.vertical_speed_m_s);
  EXPECT_DOUBLE_EQ(m.ground_speed_m_s, truth.ground_speed_m_s);
  EXPECT_NEAR(m.horizontal_airspeed_m_s, truth.horizontal_airspeed_m_s, 1e-12);
  EXPECT_NEAR(m.glide_angle_rad, truth.glide_angle_rad, 1e-12);
  EXPECT_NEAR(m.flight_path_angle_rad, truth.flight_path_angle_rad, 1e-12);
  EXPECT_NEAR(m.lift_to_drag, truth.lift_to_drag, 1e-12);
}

TEST(Sensors, NoiseHasTheConfiguredSpreadAndIsSeeded) {
  const auto ac = updraft::test::k20_aircraft();
  const auto truth = steady_glide(ac, 0.0, {0.0, 0.0}, 0.0);
  const SensorModel sensors(ac, {0.0, 0.0, 0.2, 0.0});
  Rng a(42), b(42);
  double sum = 0.0, sq = 0.0;
  constexpr int kN = 20000;
  for (int i = 0; i < kN; ++i) {
    const auto m = sensors.measure(truth, a);
    EXPECT_EQ(m.vertical_speed_m_s, sensors.measure(truth, b).vertical_speed_m_s);
    EXPECT_DOUBLE_EQ(m.airspeed_m_s, truth.airspeed_m_s);
    const double e = m.vertical_speed_m_s - truth.vertical_speed_m_s;
    sum += e;
    sq += e * e;
  }
  EXPECT_NEAR(sum / kN, 0.0, 0.01);
  EXPECT_NEAR(std::sqrt(sq / kN), 0.2, 0.005);
}
