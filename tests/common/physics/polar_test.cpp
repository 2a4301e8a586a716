#include "physics/polar.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "util/error.h"
#include "util/units.h"

using namespace updraft;
using namespace updraft::physics;
using ::testing::HasSubstr;

namespace {

const std::string kData = UPDRAFT_TEST_DATA_DIR;

// An XFoil 6.99 export, as XFoil writes it (underscored column names).
constexpr const char* kXfoil = R"(
       XFOIL         Version 6.99

 Calculated polar for: NACA 2412

 1 1 Reynolds number fixed          Mach number fixed

 xtrf =   1.000 (top)        1.000 (bottom)
 Mach =   0.000     Re =     0.100 e 6     Ncrit =   9.000

   alpha    CL        CD       CDp       CM     Top_Xtr  Bot_Xtr
  ------ -------- --------- --------- -------- -------- --------
  -2.000  -0.0120   0.01390   0.00610  -0.0480   0.8000   0.3000
   0.000   0.2100   0.01250   0.00520  -0.0520   0.7500   0.4000
   2.000   0.4300   0.01300   0.00560  -0.0540   0.6500   0.5000
   4.000   0.6400   0.01450   0.00660  -0.0550   0.5500   0.6000
)";

// An XFLR5 plane polar export: CD already includes the induced drag.
constexpr const char* kPlane = R"(xflr5 v6.61

Plane name :        Glider
Polar name :        T1-5.0 m/s-VLM2

   alpha      Beta        CL          CDi          CDv          CD           CY           Cl           Cm
 -1.000      0.000      0.1000      0.0003      0.0120      0.0123      0.0000      0.0000      0.0100
  0.000      0.000      0.2000      0.0011      0.0115      0.0126      0.0000      0.0000      0.0000
  1.000      0.000      0.3000      0.0025      0.0118      0.0143      0.0000      0.0000     -0.0100
)";

std::string error_of(const std::string& text) {
  try {
    parse_polar_text(text, "bad.txt");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(PolarImport, RealXflr5AirfoilExportsLoadAsTheyAre) {
  for (const char* file : {"AG35_T1_Re0.100_M0.00_N9.0.txt", "CLARK-YS_T1_Re0.100_M0.00_N9.0.txt"}) {
    const auto t = read_polar_file(kData + "/" + file);
    EXPECT_EQ(t.kind, PolarKind::kAirfoil) << file;
    EXPECT_GT(t.alpha_rad.size(), 200u) << file;
  }
  const auto ag35 = read_polar_file(kData + "/AG35_T1_Re0.100_M0.00_N9.0.txt");
  // First and last data rows of the file.
  EXPECT_NEAR(rad_to_deg(ag35.alpha_rad.front()), -10.0, 1e-12);
  EXPECT_DOUBLE_EQ(ag35.lift_coefficient.front(), -0.4910);
  EXPECT_DOUBLE_EQ(ag35.drag_coefficient.front(), 0.09886);
  EXPECT_NEAR(rad_to_deg(ag35.alpha_rad.back()), 21.6, 1e-12);
  EXPECT_DOUBLE_EQ(ag35.lift_coefficient.back(), 0.7392);
  EXPECT_EQ(ag35.alpha_rad.size(), 224u);
}

TEST(PolarImport, XfoilExport) {
  const auto t = parse_polar_text(kXfoil, "naca.txt");
  EXPECT_EQ(t.kind, PolarKind::kAirfoil);
  ASSERT_EQ(t.alpha_rad.size(), 4u);
  EXPECT_DOUBLE_EQ(t.lift_coefficient[1], 0.21);
  EXPECT_DOUBLE_EQ(t.drag_coefficient[3], 0.0145);
}

TEST(PolarImport, Xflr5PlanePolarIsFoundByItsColumns) {
  const auto t = parse_polar_text(kPlane, "plane.txt");
  EXPECT_EQ(t.kind, PolarKind::kPlane);
  ASSERT_EQ(t.alpha_rad.size(), 3u);
  // CD is the total column, not CDi or CDv.
  EXPECT_DOUBLE_EQ(t.drag_coefficient[2], 0.0143);
  // Plane polars are not corrected again.
  const auto same = finite_wing(t, 10.0, 0.9);
  EXPECT_EQ(same.drag_coefficient, t.drag_coefficient);
}

TEST(PolarImport, MissingColumnNamesLineAndColumn) {
  const std::string text = "  alpha    CL    CDp\n  0.0  0.2  0.01\n";
  EXPECT_THAT(error_of(text), HasSubstr("bad.txt:1: header has no column 'CD'"));
}

TEST(PolarImport, NonNumericCellNamesLineAndColumn) {
  std::string text = kXfoil;
  text.replace(text.find("0.4300"), 6, "0.4x00");
  EXPECT_THAT(error_of(text), HasSubstr("bad.txt:15: column CL: '0.4x00' is not a number"));
}

TEST(PolarImport, NanCellIsRejected) {
  std::string text = kXfoil;
  text.replace(text.find("0.01450"), 7, "nan    ");
  EXPECT_THAT(error_of(text), HasSubstr("bad.txt:16: column CD: 'nan' is not a finite number"));
}

TEST(PolarImport, AlphaNotIncreasingIsRejected) {
  std::string text = kXfoil;
  text.replace(text.find("   4.000"), 8, "   1.000");
  EXPECT_THAT(error_of(text), HasSubstr("bad.txt:16: alpha 1.000 does not increase"));
}

TEST(PolarImport, NoHeaderAndTooFewColumns) {
  EXPECT_THAT(error_of("just some text\n1 2 3\n"), HasSubstr("no header line"));
  EXPECT_THAT(error_of("alpha CL CD\n0.0 0.1\n"), HasSubstr("bad.txt:2: row has 2 columns"));
}

TEST(FiniteWing, LiftingLineCorrectionByHand) {
  // GIVEN one section point at alpha 2 deg, CL 0.43, CD 0.013; AR 10, e 0.9
  const auto t = parse_polar_text(kXfoil, "naca.txt");
  const auto wing = finite_wing(t, 10.0, 0.9);
  // THEN alpha_i = 0.43 / (pi * 0.9 * 10) = 0.0152081 rad, CD_i = 0.43^2 / (pi * 9) = 0.0065395
  EXPECT_NEAR(wing.alpha_rad[2] - t.alpha_rad[2], 0.0152081, 1e-7);
  EXPECT_NEAR(wing.drag_coefficient[2], 0.013 + 0.0065395, 1e-7);
  EXPECT_EQ(wing.lift_coefficient, t.lift_coefficient);
}

TEST(Polar, InterpolatesAndAddsParasiteDrag) {
  const Polar p(parse_polar_text(kXfoil, "naca.txt"), 0.01);
  EXPECT_NEAR(p.lift_coefficient(0.0), 0.21, 1e-12);
  EXPECT_NEAR(p.drag_coefficient(0.0), 0.0225, 1e-12);
  EXPECT_TRUE(p.covers(deg_to_rad(3.0)));
  EXPECT_FALSE(p.covers(deg_to_rad(4.5)));
  EXPECT_FALSE(p.covers(std::nan("")));
}
