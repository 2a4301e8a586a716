#include "physics/thermals.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using namespace updraft::physics;

namespace {

ThermalFieldConfig allen_config() {
  ThermalFieldConfig c;
  c.model = ThermalModel::kAllen;
  c.convective_velocity_m_s = 2.5;
  c.layer_depth_m = 1400.0;
  c.area_m2 = 4.0e7;
  return c;
}

std::vector<Updraft> four_average_updrafts() {
  return {{0, 0, 1, 1}, {3000, 0, 1, 1}, {0, 3000, 1, 1}, {3000, 3000, 1, 1}};
}

}  // namespace

TEST(AllenUpdraft, CentreAndSinkByHand) {
  // GIVEN w* = 2.5 m/s, z_i = 1400 m, at z = 700 m (z/z_i = 0.5), four average updrafts
  const ThermalField field(allen_config(), four_average_updrafts());
  // THEN r_bar = 0.102 (0.5)^(1/3) (1 - 0.125) 1400 = 99.173 m, w_bar = (0.5)^(1/3) 0.45 2.5
  // = 0.89291 m/s, r1 = (0.0011 r2 + 0.14) r2, wc = 3 w_bar (r2^3 - r2^2 r1)/(r2^3 - r1^3)
  // = 2.04307 m/s; at the centre the shape is 1 to 2e-6.
  EXPECT_NEAR(field.allen_outer_radius_m(700), 99.1729, 1e-3);
  EXPECT_NEAR(field.allen_centre_velocity_m_s(700), 2.043067, 1e-5);
  EXPECT_NEAR(field.vertical_m_s(0, 0, 700, 0), 2.043063, 1e-5);
  // Far from every updraft: the environmental sink -A_t w_bar / (A - A_t), A_t = 4 pi r_bar^2.
  EXPECT_NEAR(field.vertical_m_s(1500, 1500, 700, 0), -0.0027675, 1e-6);
}

TEST(AllenUpdraft, ProfileFallsFromTheCentreAndDowndraftRingAppearsHigh) {
  const ThermalField field(allen_config(), four_average_updrafts());
  double prev = field.vertical_m_s(0, 0, 700, 0);
  for (double r = 5; r <= 150; r += 5) {
    const double w = field.vertical_m_s(r, 0, 700, 0);
    EXPECT_LE(w, prev + 1e-12) << r;
    prev = w;
  }
  // At z/z_i = 0.8 the ring beside the updraft sinks faster than the environment.
  const double r2 = field.allen_outer_radius_m(0.8 * 1400);
  const double ring = field.vertical_m_s(1.5 * r2, 0, 0.8 * 1400, 0);
  const double far = field.vertical_m_s(1500, 1500, 0.8 * 1400, 0);
  EXPECT_LT(ring, far);
  // Above the convective layer there is no updraft.
  EXPECT_LE(field.vertical_m_s(0, 0, 1500, 0), 0.0);
}

TEST(AllenUpdraft, NoSinkWhenSwitchedOff) {
  auto c = allen_config();
  c.environmental_sink = false;
  const ThermalField field(c, four_average_updrafts());
  EXPECT_DOUBLE_EQ(field.vertical_m_s(1500, 1500, 700, 0), 0.0);
}

TEST(AllenUpdraft, RefusesUpdraftsThatDoNotFit) {
  auto c = allen_config();
  c.area_m2 = 1.0e4;
  EXPECT_THROW(ThermalField(c, four_average_updrafts()), std::invalid_argument);
  c.layer_depth_m = 0;
  EXPECT_THROW(ThermalField(c, {}), std::invalid_argument);
}

TEST(BellThermals, GaussianAndGedeonByHand) {
  ThermalFieldConfig c;
  c.model = ThermalModel::kGaussian;
  const ThermalField gauss(c, {{0, 0, 3.0, 100.0}});
  EXPECT_DOUBLE_EQ(gauss.vertical_m_s(0, 0, 500, 0), 3.0);
  EXPECT_NEAR(gauss.vertical_m_s(100, 0, 500, 0), 3.0 * std::exp(-1.0), 1e-12);
  c.model = ThermalModel::kGedeon;
  const ThermalField gedeon(c, {{0, 0, 3.0, 100.0}});
  EXPECT_DOUBLE_EQ(gedeon.vertical_m_s(0, 0, 500, 0), 3.0);
  EXPECT_NEAR(gedeon.vertical_m_s(0, 100, 500, 0), 0.0, 1e-12);
  // Sinking ring outside R: at r = 1.5 R, w = 3 exp(-2.25) (1 - 2.25).
  EXPECT_NEAR(gedeon.vertical_m_s(150, 0, 500, 0), 3.0 * std::exp(-2.25) * -1.25, 1e-12);
}

TEST(ThermalField, DriftsWithTheWind) {
  auto c = allen_config();
  c.wind_east_m_s = 4.0;
  c.wind_north_m_s = -1.0;
  const ThermalField field(c, four_average_updrafts());
  for (double t : {0.0, 10.0, 300.0}) {
    EXPECT_DOUBLE_EQ(field.vertical_m_s(20 + 4.0 * t, 10 - 1.0 * t, 600, t), field.vertical_m_s(20, 10, 600, 0)) << t;
  }
  EXPECT_DOUBLE_EQ(field.at_time(1, 100).x_m, 3000 + 400);
}

TEST(ThermalField, SeededPlacementRepeats) {
  const auto a = ThermalField::random(allen_config(), 6, 5000, 42);
  const auto b = ThermalField::random(allen_config(), 6, 5000, 42);
  const auto other = ThermalField::random(allen_config(), 6, 5000, 43);
  ASSERT_EQ(a.size(), 6u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.at_time(i, 0).x_m, b.at_time(i, 0).x_m);
    EXPECT_LE(std::abs(a.at_time(i, 0).x_m), 5000);
  }
  EXPECT_NE(a.at_time(0, 0).x_m, other.at_time(0, 0).x_m);
}
