#include "experiment/config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "util/error.h"

using namespace updraft;
using namespace updraft::experiment;
using ::testing::HasSubstr;

namespace {

const std::string kPresets = std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments";

std::string quick_text() {
  std::ifstream in(kPresets + "/quick.textproto");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// 1-based line of the first occurrence of `needle` in `text`.
int line_of(const std::string& text, const std::string& needle) {
  const auto pos = text.find(needle);
  return pos == std::string::npos ? -1 : 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

std::string error_of(const std::string& text) {
  try {
    parse_experiment(text, "exp.textproto", kPresets);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(ExperimentFile, PresetsLoad) {
  const auto paper = load_experiment(kPresets + "/paper.textproto");
  EXPECT_EQ(paper.name(), "paper");
  EXPECT_EQ(paper.runs(), 500u);
  ASSERT_EQ(paper.alpha_deg.size(), 13u);
  EXPECT_DOUBLE_EQ(paper.alpha_deg.front(), -1.0);
  EXPECT_DOUBLE_EQ(paper.alpha_deg[1], -0.5);
  EXPECT_DOUBLE_EQ(paper.alpha_deg.back(), 5.0);
  EXPECT_EQ(paper.features.input_count(), 64u);
  EXPECT_EQ(paper.w_eval_m_s.size(), 401u);
  const auto quick = load_experiment(kPresets + "/quick.textproto");
  EXPECT_EQ(quick.name(), "quick");
  EXPECT_LT(quick.total_runs(), 100u);
}

TEST(ExperimentFile, DefaultsAreFilledIn) {
  const std::string text = replaced(quick_text(), "certainty_tolerance: 0.05", "");
  const auto spec = parse_experiment(text, "exp.textproto", kPresets);
  EXPECT_TRUE(spec.proto.sweep().has_certainty_tolerance());
  EXPECT_DOUBLE_EQ(spec.proto.sweep().certainty_tolerance(), 0.05);
}

TEST(ExperimentFile, UnknownFieldNamesLineAndField) {
  const std::string text = replaced(quick_text(), "mass_kg: 0.28", "mass_kg: 0.28\n  colour: 3");
  const int line = line_of(text, "colour");
  EXPECT_THAT(error_of(text), HasSubstr(fmt::format("exp.textproto:{}:", line)));
  EXPECT_THAT(error_of(text), HasSubstr("no field named \"colour\""));
}

TEST(ExperimentFile, MissingRequiredValue) {
  const std::string text = replaced(quick_text(), "mass_kg: 0.28", "");
  EXPECT_THAT(error_of(text), HasSubstr("aircraft.mass_kg: missing; required, allowed (0, 100000] kg"));
  EXPECT_THAT(error_of(replaced(quick_text(), "seed: 20110315", "")), HasSubstr("sweep.seed: missing"));
}

TEST(ExperimentFile, APolarNameTheFileSystemRefusesIsAnInputError) {
  // Found by fuzzing (tests/fuzz/experiment_fuzz.cpp): a polar_file too long for the file
  // system threw std::filesystem::filesystem_error out of the reader.
  const std::string text = replaced(quick_text(), "../aircraft/AG35_T1_Re0.100_M0.00_N9.0.txt", std::string(5000, 'x'));
  EXPECT_THAT(error_of(text), HasSubstr("aircraft.polar_file"));
  EXPECT_THAT(error_of(text), HasSubstr("is not a readable file (File name too long)"));
}

TEST(ExperimentFile, NegativeMass) {
  const std::string text = replaced(quick_text(), "mass_kg: 0.28", "mass_kg: -1");
  EXPECT_EQ(error_of(text), fmt::format("exp.textproto:{}: aircraft.mass_kg: -1 is out of range; allowed (0, "
                                        "100000] kg",
                                        line_of(text, "mass_kg")));
}

TEST(ExperimentFile, AlphaOutsideThePolar) {
  const std::string text = replaced(quick_text(), "alpha_max_deg: 5.0", "alpha_max_deg: 40.0");
  EXPECT_THAT(error_of(text), HasSubstr(fmt::format("exp.textproto:{}: sweep.alpha_max_deg: alpha ",
                                                    line_of(text, "alpha_max_deg"))));
  EXPECT_THAT(error_of(text), HasSubstr("deg is outside the polar"));
}

TEST(ExperimentFile, ZeroRuns) {
  const std::string text = replaced(quick_text(), "runs: 8", "runs: 0");
  EXPECT_THAT(error_of(text), HasSubstr(fmt::format("exp.textproto:{}: sweep.runs: 0 is out of range; allowed [1, "
                                                    "1000000]",
                                                    line_of(text, "  runs: 0"))));
}

TEST(ExperimentFile, EmptyGrids) {
  EXPECT_THAT(error_of(replaced(quick_text(), "alpha_max_deg: 5.0", "alpha_max_deg: -3.0")),
              HasSubstr("sweep.alpha_max_deg: -3 is below alpha_min_deg -1"));
  EXPECT_THAT(error_of(replaced(quick_text(), "alpha_step_deg: 1.0", "alpha_step_deg: 0")),
              HasSubstr("sweep.alpha_step_deg: 0 is out of range; allowed (0, 90] deg"));
  EXPECT_THAT(error_of(replaced(quick_text(), "alpha_step_deg: 1.0", "alpha_step_deg: 0.7")),
              HasSubstr("is not a whole number of steps"));
  const std::string no_features =
      replaced(quick_text(),
               "feature: [AIRSPEED, HORIZONTAL_AIRSPEED, GROUND_SPEED, VERTICAL_SPEED,\n"
               "            ANGLE_OF_ATTACK, LIFT_TO_DRAG, GLIDE_ANGLE, FLIGHT_PATH_ANGLE]",
               "");
  EXPECT_THAT(error_of(no_features), HasSubstr("features.feature: missing"));
}

TEST(ExperimentFile, BadValuesOfOtherKinds) {
  EXPECT_THAT(error_of(replaced(quick_text(), "runs: 8", "runs: -8")), HasSubstr("exp.textproto:"));
  EXPECT_THAT(error_of(replaced(quick_text(), "learning_rate: 0.01", "learning_rate: nan")),
              HasSubstr("training.learning_rate: nan is out of range"));
  EXPECT_THAT(error_of(replaced(quick_text(), "w_max_m_s: 2.0", "w_max_m_s: -3.0")),
              HasSubstr("training.w_max_m_s: -3 must be greater than w_min_m_s -2"));
  EXPECT_THAT(error_of(replaced(quick_text(), "window: 8", "window: 0")), HasSubstr("features.window: 0"));
  EXPECT_THAT(error_of(replaced(quick_text(), "name: \"quick\"", "name: \"../x\"")), HasSubstr("name: '../x' may hold"));
  EXPECT_THAT(error_of(replaced(quick_text(), "AG35_T1_Re0.100_M0.00_N9.0.txt", "nope.txt")),
              HasSubstr("aircraft.polar_file: '"));
}

TEST(ExperimentFile, MalformedPolarFileStopsTheLoad) {
  // The polar's own error (file and line) comes through unchanged.
  const std::string text = replaced(quick_text(), "../aircraft/AG35_T1_Re0.100_M0.00_N9.0.txt",
                                    std::string(UPDRAFT_TEST_DATA_DIR) + "/bad_polar_nan.txt");
  EXPECT_THAT(error_of(text), HasSubstr("bad_polar_nan.txt:13: column CD: 'nan' is not a finite number"));
}

TEST(Grid, MultipliesRatherThanAccumulates) {
  const auto g = make_grid(-2.0, 2.0, 0.01, "w");
  ASSERT_EQ(g.size(), 401u);
  EXPECT_DOUBLE_EQ(g[200], 0.0);
  EXPECT_DOUBLE_EQ(g[300], 1.0);
  EXPECT_DOUBLE_EQ(g.back(), 2.0);
}
