#include "detection/sink_polar.h"

#include <gtest/gtest.h>

#include <cmath>

#include "detection/kinematics.h"
#include "physics/atmosphere.h"
#include "util/error.h"
#include "util/units.h"
#include "support/polars.h"

using namespace updraft;
using namespace updraft::detection;

namespace {

using test::ask21;

physics::Aircraft parabolic_aircraft() {
  // CL = 0.1 + 5.5 alpha, CD = 0.012 + 0.025 CL^2; 350 kg, 12 m^2.
  physics::PolarTable t;
  t.kind = physics::PolarKind::kPlane;
  for (int i = -4; i <= 10; ++i) {
    const double a = deg_to_rad(i);
    const double cl = 0.1 + 5.5 * a;
    t.alpha_rad.push_back(a);
    t.lift_coefficient.push_back(cl);
    t.drag_coefficient.push_back(0.012 + 0.025 * cl * cl);
  }
  return physics::Aircraft{"parabolic", 350.0, 12.0, 0.7, 17.0, 0.0, physics::Polar(t)};
}

}  // namespace

TEST(SinkPolar, ThroughThreePointsExactly) {
  const auto p = ask21();
  EXPECT_NEAR(p.sink_m_s(80.0 / 3.6), 0.70, 1e-12);
  EXPECT_NEAR(p.sink_m_s(100.0 / 3.6), 0.82, 1e-12);
  EXPECT_NEAR(p.sink_m_s(140.0 / 3.6), 1.60, 1e-12);
  // Divided differences by hand: a = ((1.60-0.82)/11.111 - (0.82-0.70)/5.556) / 16.667
  // = (0.0702 - 0.0216) / 16.667 = 0.002916 s/m
  const auto [a, b, c] = p.coefficients();
  EXPECT_NEAR(a, 0.002916, 1e-6);
  EXPECT_NEAR(p.min_sink_airspeed_m_s(), -b / (2 * a), 1e-12);
  EXPECT_LT(p.min_sink_m_s(), 0.70);
  EXPECT_GT(p.min_sink_m_s(), 0.5);
}

TEST(SinkPolar, TurnAndDensityScaleAsTheyShould) {
  const auto p = ask21();
  const double v = 25.0;
  // GIVEN 60 deg of bank: n = 2, sink = 2^1.5 sink(V / sqrt 2)
  EXPECT_NEAR(p.sink_m_s(v, deg_to_rad(60.0), 1.0), std::pow(2.0, 1.5) * p.sink_m_s(v / std::sqrt(2.0)), 1e-12);
  // Level and at sea level: the plain polar.
  EXPECT_DOUBLE_EQ(p.sink_m_s(v, 0.0, 1.0), p.sink_m_s(v));
  // Density ratio 0.81: sqrt = 0.9, sink = sink(0.9 V) / 0.9
  EXPECT_NEAR(p.sink_m_s(v, 0.0, 0.81), p.sink_m_s(0.9 * v) / 0.9, 1e-12);
}

TEST(SinkPolar, RejectsWhatIsNoPolar) {
  // Concave: sink falls at both ends.
  try {
    SinkPolar::from_points({{{20.0, 1.0}, {25.0, 0.5}, {30.0, 0.0}}}, "polar.txt");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("polar.txt"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SinkPolar::from_points({{{20.0, 1.0}, {20.0, 0.8}, {30.0, 1.5}}}), InputError);
  EXPECT_THROW(SinkPolar::from_points({{{20.0, NAN}, {25.0, 0.8}, {30.0, 1.5}}}), InputError);
  EXPECT_THROW(SinkPolar::from_points({{{-20.0, 1.0}, {25.0, 0.8}, {30.0, 1.5}}}), InputError);
}

TEST(SinkPolar, FitsTheAircraftsOwnGlides) {
  const auto ac = parabolic_aircraft();
  const auto p = SinkPolar::from_aircraft(ac);
  // Near minimum sink and best glide the fit is within a few cm/s of the steady glides.
  double best_sink = 1e9;
  for (int i = 2; i <= 10; ++i) {  // 27 ... 17 m/s, minimum sink near 20 m/s
    const auto g = physics::steady_glide(ac, deg_to_rad(i), {}, 0.0);
    best_sink = std::min(best_sink, g.sink_rate_m_s);
    EXPECT_NEAR(p.sink_m_s(g.airspeed_m_s), g.sink_rate_m_s, 0.06) << "alpha " << i << " deg";
  }
  EXPECT_NEAR(p.min_sink_m_s(), best_sink, 0.05);
}

TEST(SinkPolar, TurningSinkAgreesWithTheAircraftsOwnSteadyTurn) {
  // Independent of the formula: the aircraft model's own coordinated turn (physics::
  // steady_turn) at the same lift coefficient gives the airspeed and sink that the fitted
  // polar's n^1.5 sink(V / sqrt(n)) must reproduce, to the fit's accuracy.
  const auto ac = parabolic_aircraft();
  const auto p = SinkPolar::from_aircraft(ac);
  for (double bank_deg : {20.0, 35.0, 45.0}) {
    for (int a = 3; a <= 8; ++a) {
      const auto turn = physics::steady_turn(ac, deg_to_rad(a), deg_to_rad(bank_deg), {}, 0.0);
      EXPECT_NEAR(p.sink_m_s(turn.airspeed_m_s, deg_to_rad(bank_deg), 1.0), turn.sink_rate_m_s,
                  0.08 * turn.sink_rate_m_s)
          << "bank " << bank_deg << " alpha " << a;
    }
  }
}

TEST(Kinematics, StraightGlideInStillAirHasNoNetto) {
  const auto p = ask21();
  Kinematics k(p);
  const double v = 25.0, sink = p.sink_m_s(v, 0.0, 1.0);
  std::optional<Motion> m;
  for (int i = 0; i < 5; ++i) {
    Observation o;
    o.t_s = i * 1.0;
    o.x_m = 25.0 * i;  // due east
    o.m.airspeed_m_s = v;
    o.m.vertical_speed_m_s = -sink;
    o.z_m = 0.0;
    m = k.update(o);
    EXPECT_EQ(m.has_value(), i > 0);
  }
  EXPECT_NEAR(m->track_rad, M_PI / 2, 1e-12);
  EXPECT_NEAR(m->turn_rate_rad_s, 0.0, 1e-12);
  EXPECT_NEAR(m->netto_m_s, 0.0, 1e-12);
  EXPECT_FALSE(m->circling);
}

TEST(Kinematics, CircleGivesBankAndTurningSink) {
  const auto p = ask21();
  Kinematics k(p);
  // GIVEN a circle of radius 100 m flown at 25 m/s: omega = 0.25 rad/s,
  // bank = atan(V omega / g) = atan(6.25 / 9.80665) = 32.5 deg
  const double v = 25.0, r = 100.0, omega = v / r, dt = 0.1;
  const double bank = std::atan(v * omega / 9.80665);
  const double sink = p.sink_m_s(v, bank, 1.0);
  const double lift = 1.5;  // air rising at 1.5 m/s
  std::optional<Motion> m;
  for (int i = 0; i < 40; ++i) {
    const double phi = omega * dt * i;  // angle around the centre, clockwise from north
    Observation o;
    o.t_s = dt * i;
    o.x_m = r * std::sin(phi);
    o.y_m = r * std::cos(phi);
    o.m.airspeed_m_s = v;
    o.m.vertical_speed_m_s = lift - sink;
    m = k.update(o);
  }
  EXPECT_NEAR(m->turn_rate_rad_s, omega, 1e-9);  // the chord turns as the aircraft does
  EXPECT_NEAR(m->bank_rad, bank, 1e-9);
  EXPECT_TRUE(m->circling);
  EXPECT_NEAR(m->netto_m_s, lift, 1e-9);
}

TEST(Kinematics, RemovesTheClimbFromSlowingDownUnlessCompensated) {
  const auto p = ask21();
  Kinematics raw(p), te(p);
  // GIVEN 30 m/s -> 28 m/s in 1 s with a raw climb of 2 m/s: (28^2 - 30^2) / (2 g) = -5.914 m
  Observation a, b;
  a.m.airspeed_m_s = 30.0;
  a.m.vertical_speed_m_s = 2.0;
  b = a;
  b.t_s = 1.0;
  b.m.airspeed_m_s = 28.0;
  raw.update(a);
  const auto m = raw.update(b);
  EXPECT_NEAR(m->te_climb_m_s, 2.0 + (28.0 * 28.0 - 30.0 * 30.0) / (2.0 * 9.80665), 1e-12);
  a.te_compensated = b.te_compensated = true;
  te.update(a);
  EXPECT_DOUBLE_EQ(te.update(b)->te_climb_m_s, 2.0);
}

TEST(Kinematics, DensityAtAltitudeRaisesTheSink) {
  const auto p = ask21();
  Kinematics k(p);
  Observation a;
  a.z_m = 2000.0;
  a.m.airspeed_m_s = 25.0;
  a.m.vertical_speed_m_s = -1.0;
  a.x_m = 0.0;
  Observation b = a;
  b.t_s = 1.0;
  b.x_m = 25.0;
  k.update(a);
  const auto m = k.update(b);
  const double sigma = physics::IsaAtmosphere::density_kg_m3(2000.0) / physics::IsaAtmosphere::kSeaLevelDensity_kg_m3;
  EXPECT_NEAR(m->polar_sink_m_s, p.sink_m_s(25.0 * std::sqrt(sigma)) / std::sqrt(sigma), 1e-12);
  EXPECT_GT(m->polar_sink_m_s, p.sink_m_s(25.0));
}

TEST(Kinematics, RefusesAnObservationWithoutAirspeed) {
  Kinematics k(ask21());
  Observation o;
  o.m.airspeed_m_s = NAN;
  EXPECT_THROW(k.update(o), InputError);
}
