#include "physics/atmosphere.h"

#include <gtest/gtest.h>

using updraft::physics::IsaAtmosphere;

TEST(IsaAtmosphere, SeaLevelMatchesTheStandardTable) {
  EXPECT_DOUBLE_EQ(IsaAtmosphere::density_kg_m3(0.0), 1.225);
  EXPECT_DOUBLE_EQ(IsaAtmosphere::temperature_K(0.0), 288.15);
  // ISA table: mu(15 C) = 1.7894e-5 Pa s.
  EXPECT_NEAR(IsaAtmosphere::dynamic_viscosity_Pa_s(0.0), 1.7894e-5, 0.0005e-5);
}

TEST(IsaAtmosphere, ThousandMetres) {
  // ISA table: 1.1117 kg/m^3, 281.65 K at 1000 m.
  EXPECT_NEAR(IsaAtmosphere::density_kg_m3(1000.0), 1.1117, 1e-4);
  EXPECT_DOUBLE_EQ(IsaAtmosphere::temperature_K(1000.0), 281.65);
  EXPECT_LT(IsaAtmosphere::dynamic_viscosity_Pa_s(1000.0), IsaAtmosphere::dynamic_viscosity_Pa_s(0.0));
}

TEST(IsaAtmosphere, ReynoldsNumberByHand) {
  // GIVEN the paper's implied aircraft: c = 0.2 m at 9 m/s, sea level
  // THEN Re = 1.225 * 9 * 0.2 / 1.78930e-5 = 123 233 (the paper's -1 deg figure is 123 096)
  EXPECT_NEAR(IsaAtmosphere::reynolds_number(9.0, 0.2, 0.0), 123233.0, 5.0);
}
