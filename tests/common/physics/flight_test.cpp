#include "physics/flight.h"
#include "physics/turn.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/aircraft.h"
#include "util/units.h"

using namespace updraft;
using namespace updraft::physics;


TEST(SteadyTurn, BankRaisesSpeedAndSinkByHand) {
  const auto ac = updraft::test::k20_aircraft();
  // 45 deg bank: n = sqrt 2, tan(theta) = n / K, V = sqrt(2 n W cos(theta) / (rho S CL))
  const auto s = steady_turn(ac, 0.0, deg_to_rad(45), {}, 0.0);
  EXPECT_NEAR(s.glide_angle_rad, 0.0705932, 1e-6);
  EXPECT_NEAR(s.airspeed_m_s, 9.505025, 1e-5);
  EXPECT_NEAR(s.sink_rate_m_s, 0.670433, 1e-5);
  // About n^1.5 the straight sink (1.6787 against 1.6818).
  EXPECT_NEAR(s.sink_rate_m_s / steady_glide(ac, 0.0, {}, 0.0).sink_rate_m_s, 1.678654, 1e-5);
  EXPECT_THROW(steady_turn(ac, 0.0, deg_to_rad(85), {}, 0.0), std::domain_error);
}

TEST(RouteFlight, StraightLegThenCircle) {
  const auto ac = updraft::test::k20_aircraft();
  const std::vector<RouteLeg> route{
      {RouteLeg::Kind::kStraight, deg_to_rad(90), 100.0, 0.0, 0.0},  // east, 100 m
      {RouteLeg::Kind::kCircle, 0.0, 0.0, deg_to_rad(45), 1.0},      // one right turn
  };
  RouteFlight f(ac, 0.0, route, {0, 0, 0, 500, 0, 0});
  const double v_h = steady_glide(ac, 0.0, {}, 500).horizontal_airspeed_m_s;
  // Straight east in still air: x grows by V_H dt, y stays.
  f.step(1.0, {});
  EXPECT_NEAR(f.pose().x_m, v_h, 1e-9);
  EXPECT_NEAR(f.pose().y_m, 0.0, 1e-9);
  EXPECT_LT(f.pose().z_m, 500.0);
  while (f.leg() == 0) f.step(0.01, {});
  // One full turn at 45 deg takes 2 pi V_H / (g tan 45): 6.0748 s with the turn's V_H at
  // sea level, times sqrt(1.225 / rho(500 m) = 1.16727) = 1.02442 at 500 m: 6.2231 s.
  const double t_turn_start = f.pose().t_s;
  while (!f.finished()) f.step(0.001, {});
  EXPECT_NEAR(f.pose().t_s - t_turn_start, 6.2231, 0.01);
  EXPECT_NEAR(std::remainder(f.pose().heading_rad - deg_to_rad(90), 2 * M_PI), 0.0, 0.01);
}

TEST(RouteFlight, LiftAndWindMoveTheGlider) {
  const auto ac = updraft::test::k20_aircraft();
  RouteFlight f(ac, 0.0, {{RouteLeg::Kind::kStraight, 0.0, 1000.0, 0.0, 0.0}}, {0, 0, 0, 500, 0, 0});
  const auto s = f.step(2.0, {1.0, 3.0, 0.0});  // heading north, 3 m/s wind from the west
  EXPECT_NEAR(f.pose().x_m, 6.0, 1e-9);
  EXPECT_NEAR(f.pose().z_m, 500.0 + 2.0 * (1.0 - s.sink_rate_m_s), 1e-9);
  EXPECT_NEAR(s.vertical_speed_m_s, 1.0 - s.sink_rate_m_s, 1e-12);
}

TEST(Turn, RadiusRateAndBankOfACoordinatedTurnAgree) {
  using namespace updraft::physics;
  const double bank_rad = updraft::deg_to_rad(40.0);
  // 20 m/s at 40 deg: 48.6 m (ArduPilot's loiter circle in the EKF's options says 49 m).
  EXPECT_NEAR(turn_radius_m(20.0, bank_rad), 400.0 / (9.80665 * std::tan(bank_rad)), 1e-12);
  EXPECT_NEAR(turn_radius_m(20.0, bank_rad), 48.6, 0.05);
  // Once round the circle: V / r is the rate, and the bank is got back from it.
  for (double v : {8.0, 20.0, 45.0}) {
    EXPECT_NEAR(turn_rate_rad_s(v, bank_rad) * turn_radius_m(v, bank_rad), v, 1e-9 * v);
    EXPECT_NEAR(bank_for_turn_rate_rad(v, turn_rate_rad_s(v, bank_rad)), bank_rad, 1e-12);
  }
  // Twice the speed at one bank: four times the radius, half the rate.
  EXPECT_NEAR(turn_radius_m(40.0, bank_rad), 4.0 * turn_radius_m(20.0, bank_rad), 1e-9);
  EXPECT_NEAR(turn_rate_rad_s(40.0, bank_rad), 0.5 * turn_rate_rad_s(20.0, bank_rad), 1e-12);
}
