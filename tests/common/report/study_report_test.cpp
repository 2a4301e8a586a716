// The study's report: who reproduces each finding, the closest variant, what resists.
#include "report/study_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "report/tables.h"

using namespace updraft;
using ::testing::HasSubstr;

namespace {

experiment::ZoneSummary zones(double width, double spread, double centre) {
  experiment::ZoneSummary z;
  z.max_width_m_s = width;
  z.spread_m_s = spread;
  z.mean_centre_m_s = centre;
  z.width_near_paper = std::abs(width - 0.6) <= 0.15;
  z.varies_with_alpha = spread > 0.02;
  z.asymmetric = std::abs(centre) > 0.005;
  return z;
}

}  // namespace

TEST(StudyReport, SaysWhoReproducesEachFindingAndWhichVariantIsClosest) {
  // GIVEN the tiny study's three variants with made-up zones: the base reproduces nothing,
  // "skewed" all three but 0.1 m/s off the width, "vy-only" only the width
  const auto study = experiment::load_study(UPDRAFT_TEST_DATA_DIR "/studies/tiny.textproto");
  std::vector<report::StudyRow> rows{{&study.variants[0], {}, zones(0.43, 0.0, 0.0)},
                                     {&study.variants[1], {}, zones(0.70, 0.10, -0.03)},
                                     {&study.variants[2], {}, zones(0.60, 0.01, 0.0)}};
  const std::string md = report::render_study_report(study, rows, "in process");
  EXPECT_THAT(md, HasSubstr("- maximum width ≈ 0.6 m/s: 2 of 3: skewed, vy-only"));
  EXPECT_THAT(md, HasSubstr("- width varies with alpha: 1 of 3: skewed"));
  EXPECT_THAT(md, HasSubstr("- all three at once: 1 of 3: skewed"));
  EXPECT_THAT(md, HasSubstr("**skewed**"));
  EXPECT_THAT(md, HasSubstr("distance 0.17"));  // 0.1 / 0.6
  EXPECT_THAT(md, ::testing::Not(HasSubstr("What no variant reproduces")));
}

TEST(StudyReport, AFindingNoVariantReproducesIsNamedWithTheNearest) {
  const auto study = experiment::load_study(UPDRAFT_TEST_DATA_DIR "/studies/tiny.textproto");
  std::vector<report::StudyRow> rows{{&study.variants[0], {}, zones(0.43, 0.0, 0.0)},
                                     {&study.variants[1], {}, zones(0.93, 0.015, -0.02)},
                                     {&study.variants[2], {}, zones(0.60, 0.01, 0.0)}};
  const std::string md = report::render_study_report(study, rows, "in process");
  EXPECT_THAT(md, HasSubstr("- width varies with alpha: none of the variants"));
  EXPECT_THAT(md, HasSubstr("## What no variant reproduces"));
  EXPECT_THAT(md, HasSubstr("**The width varies with alpha.** The largest spread over alpha is 0.015 m/s (skewed)"));
  EXPECT_THAT(md, ::testing::Not(HasSubstr("**The zone is asymmetric")));
}

TEST(ReportTables, MarkdownAndCsvQuoteWhatWouldBreakThem) {
  report::MarkdownTable t({"a", "b"}, "lr");
  t.row({"x|y", "1"});
  EXPECT_EQ(t.str(), "| a | b |\n|---|---:|\n| x\\|y | 1 |\n");
  EXPECT_THROW(t.row({"only one"}), std::invalid_argument);
  EXPECT_EQ(report::cell(NAN, "{:.1f}"), "–");
  EXPECT_EQ(report::cell(1.25, "{:.1f}"), "1.2");
}
