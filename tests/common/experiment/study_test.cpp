#include "experiment/study.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "experiment/aggregate.h"
#include "experiment/sweep.h"
#include "support/subprocess.h"
#include "util/error.h"

using namespace updraft;
using namespace updraft::experiment;
using updraft::test::TempDir;

namespace {

std::string error_of(const std::string& text, const TempDir& tmp) {
  const std::string path = tmp.path() + "/s.textproto";
  std::ofstream(path) << text;
  try {
    load_study(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Study, VariantsChangeOnlyWhatTheySayAndListsAreReplaced) {
  const auto s = load_study(UPDRAFT_TEST_DATA_DIR "/studies/tiny.textproto");
  ASSERT_EQ(s.variants.size(), 3u);
  EXPECT_EQ(s.name, "tiny");
  const auto& base = s.variants[0].spec;
  const auto& skewed = s.variants[1].spec;
  const auto& vy = s.variants[2].spec;
  EXPECT_EQ(s.variants[0].name, "base");
  EXPECT_EQ(s.variants[1].axis, "training w");
  EXPECT_EQ(skewed.proto.training().w_min_m_s(), -3.0);
  EXPECT_EQ(skewed.proto.training().w_max_m_s(), 1.0);
  // Everything else as the base: the same training length, sensors and sweep.
  EXPECT_EQ(skewed.proto.training().epochs(), base.proto.training().epochs());
  EXPECT_EQ(skewed.proto.sweep().seed(), base.proto.sweep().seed());
  EXPECT_EQ(skewed.features, base.features);
  // A repeated field set by a variant replaces the base's list (not appended to it).
  ASSERT_EQ(vy.features.features.size(), 1u);
  EXPECT_EQ(vy.features.features[0], learning::Feature::kVerticalSpeed);
  EXPECT_EQ(vy.features.window, 4u);
  EXPECT_EQ(base.features.features.size(), 8u);
  // The base's polar file resolves next to the base, not next to the study.
  EXPECT_TRUE(std::filesystem::exists(base.polar_path)) << base.polar_path;
  EXPECT_NE(base.polar_path.find("/deploy/aircraft/"), std::string::npos) << base.polar_path;
}

TEST(Study, BadStudiesNameTheFileAndTheVariant) {
  TempDir tmp;
  const std::string base = "base: \"" UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto\"\n";
  EXPECT_NE(error_of("name: \"x\"", tmp).find("base: missing"), std::string::npos);
  EXPECT_NE(error_of(base + "axis { name: \"a\" variant { name: \"v\" overrides: \"training { epochs: -1 }\" } }", tmp)
                .find("variant v: overrides: 1:"),
            std::string::npos);
  const auto range = error_of(base + "axis { name: \"a\" variant { name: \"v\" overrides: \"training { learning_rate: -1 }\" } }", tmp);
  EXPECT_NE(range.find("(variant v)"), std::string::npos) << range;
  EXPECT_NE(range.find("training.learning_rate"), std::string::npos) << range;
  EXPECT_NE(error_of(base + "axis { name: \"a\" variant { name: \"v\" } variant { name: \"v\" } }", tmp).find("used twice"),
            std::string::npos);
  EXPECT_NE(error_of(base + "axis { name: \"a\" variant { name: \"a/b\" } }", tmp).find("must be 1 ... 64"),
            std::string::npos);
  EXPECT_NE(error_of("base: \"nowhere.textproto\"", tmp).find("cannot open base experiment"), std::string::npos);
}

TEST(Study, ZoneSummaryByHand) {
  // GIVEN three alphas with zones [-0.2, 0.2], [-0.3, 0.4], [-0.25, 0.25] on a 0.05 grid
  const auto s = load_study(UPDRAFT_TEST_DATA_DIR "/studies/tiny.textproto");
  const auto& spec = s.variants[0].spec;
  results::SweepResults r;
  const double zones[3][2] = {{-0.2, 0.2}, {-0.3, 0.4}, {-0.25, 0.25}};
  for (int i = 0; i < 3; ++i) {
    auto* a = r.add_alpha();
    a->set_alpha_deg(i);
    auto* z = a->mutable_zone_median();
    z->set_found(true);
    z->set_lo_m_s(zones[i][0]);
    z->set_hi_m_s(zones[i][1]);
    z->set_width_m_s(zones[i][1] - zones[i][0]);
    z->set_centre_m_s((zones[i][0] + zones[i][1]) / 2);
  }
  const auto z = summarise_zones(spec, r);
  EXPECT_NEAR(z.max_width_m_s, 0.7, 1e-12);
  EXPECT_EQ(z.max_alpha_deg, 1.0);
  EXPECT_NEAR(z.min_width_m_s, 0.4, 1e-12);
  EXPECT_NEAR(z.spread_m_s, 0.3, 1e-12);
  EXPECT_NEAR(z.mean_centre_m_s, 0.05 / 3, 1e-12);
  EXPECT_NEAR(z.mean_above_m_s, 0.85 / 3, 1e-12);
  EXPECT_NEAR(z.mean_below_m_s, 0.75 / 3, 1e-12);
  EXPECT_TRUE(z.width_near_paper);    // 0.7 is within 25 % of 0.6
  EXPECT_TRUE(z.varies_with_alpha);   // 0.3 > two steps of 0.05
  EXPECT_FALSE(z.asymmetric);         // centre 0.017 < half a step; extents differ by 0.033 < a step

  // The other way round: zones all [-0.4, 0.1] (width 0.5, centre -0.15): asymmetric, not
  // varying; and all [-0.6, 0.6] (width 1.2): far from the paper's 0.6.
  for (auto& a : *r.mutable_alpha()) {
    auto* zone = a.mutable_zone_median();
    zone->set_lo_m_s(-0.4);
    zone->set_hi_m_s(0.1);
    zone->set_width_m_s(0.5);
    zone->set_centre_m_s(-0.15);
  }
  const auto shifted = summarise_zones(spec, r);
  EXPECT_TRUE(shifted.asymmetric);
  EXPECT_FALSE(shifted.varies_with_alpha);
  EXPECT_TRUE(shifted.width_near_paper);  // 0.5 is within 25 % of 0.6
  for (auto& a : *r.mutable_alpha()) {
    auto* zone = a.mutable_zone_median();
    zone->set_lo_m_s(-0.6);
    zone->set_hi_m_s(0.6);
    zone->set_width_m_s(1.2);
    zone->set_centre_m_s(0.0);
  }
  const auto wide = summarise_zones(spec, r);
  EXPECT_FALSE(wide.width_near_paper);
  EXPECT_FALSE(wide.asymmetric);
}

TEST(Study, AGridTriesEveryCombinationOfItsAxes) {
  // GIVEN two axes of two and three variants, and a grid over both
  TempDir tmp;
  const std::string path = tmp.path() + "/grid.textproto";
  std::ofstream(path) << "name: \"g\"\nbase: \"" UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto\"\n"
                      << "axis { name: \"w\" variant { name: \"w1\" overrides: \"training { w_min_m_s: -1 }\" }"
                         " variant { name: \"w3\" overrides: \"training { w_min_m_s: -3 }\" } }\n"
                      << "axis { name: \"eta\" variant { name: \"e1\" overrides: \"training { learning_rate: 0.001 }\" }"
                         " variant { name: \"e2\" overrides: \"training { learning_rate: 0.002 }\" }"
                         " variant { name: \"e3\" overrides: \"training { learning_rate: 0.003 } features { window: 2 }\" } }\n"
                      << "grid { name: \"w x eta\" axis: [\"w\", \"eta\"] }\n";
  const auto s = load_study(path);
  // THEN: the base, 2 + 3 one at a time, and 2 x 3 together
  ASSERT_EQ(s.variants.size(), 1u + 5u + 6u);
  const auto& last = s.variants.back();
  EXPECT_EQ(last.name, "w3__e3");
  EXPECT_EQ(last.axis, "w x eta");
  EXPECT_EQ(last.spec.proto.training().w_min_m_s(), -3.0);
  EXPECT_EQ(last.spec.proto.training().learning_rate(), 0.003);
  EXPECT_EQ(last.spec.features.window, 2u);
  EXPECT_EQ(last.spec.features.features, s.variants[0].spec.features.features);
  EXPECT_EQ(last.spec.proto.training().w_max_m_s(), s.variants[0].spec.proto.training().w_max_m_s());
  EXPECT_EQ(s.variants[6].name, "w1__e1");
  EXPECT_EQ(s.variants[6].spec.proto.training().learning_rate(), 0.001);
  EXPECT_EQ(s.variants[6].spec.proto.training().w_min_m_s(), -1.0);
}

TEST(Study, AGridNamesOnlyAxesItHas) {
  TempDir tmp;
  const std::string base = "base: \"" UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto\"\n";
  const std::string axis = "axis { name: \"a\" variant { name: \"v\" overrides: \"training { epochs: 3 }\" } }\n";
  EXPECT_NE(error_of(base + axis + "grid { name: \"g\" axis: [\"a\", \"nope\"] }", tmp).find("grid g: no axis named 'nope'"),
            std::string::npos);
  EXPECT_NE(error_of(base + axis + "grid { name: \"g\" axis: [\"a\"] }", tmp).find("grid g: name two axes or more"),
            std::string::npos);
}

TEST(Study, TheDistanceToThePaperIsEachFindingsShortfall) {
  const auto spec = load_experiment(UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto");
  const double step = spec.proto.sweep().w_eval_step_m_s();
  ZoneSummary z;
  z.max_width_m_s = 0.6;
  z.spread_m_s = 3 * step;
  z.varies_with_alpha = true;
  z.mean_centre_m_s = -step;
  z.asymmetric = true;
  EXPECT_EQ(distance_to_paper(spec, z).total(), 0.0) << "all three reproduced, the width exactly";
  z.max_width_m_s = 0.66;
  EXPECT_NEAR(distance_to_paper(spec, z).total(), 0.1, 1e-12) << "reproduced, 10 % off the width";
  z.max_width_m_s = 0.45;  // 0.15 off 0.6
  z.spread_m_s = 0.5 * step;
  z.varies_with_alpha = false;  // 1.5 steps of the 2 wanted missing
  z.mean_centre_m_s = 0.0;
  z.asymmetric = false;  // all of the half step missing
  const auto d = distance_to_paper(spec, z);
  EXPECT_DOUBLE_EQ(d.width, 0.25);
  EXPECT_DOUBLE_EQ(d.spread, 0.75);
  EXPECT_DOUBLE_EQ(d.centre, 1.0);
  EXPECT_DOUBLE_EQ(d.total(), std::sqrt(0.25 * 0.25 + 0.75 * 0.75 + 1.0));
}

TEST(Study, ReplicatesAreTheNamedVariantsFromTheSeedsAfterTheirOwnWithTheirControlNoiseAveraged) {
  const auto s = load_study(UPDRAFT_TEST_DATA_DIR "/studies/replicated.textproto");
  // base, noisy, then 3 replicates of each
  ASSERT_EQ(s.variants.size(), 2u + 6u);
  EXPECT_EQ(s.replicated, (std::vector<std::string>{"base", "noisy"}));
  EXPECT_EQ(s.seeds, 3u);
  const auto seed0 = s.variants[0].spec.proto.sweep().seed();
  for (unsigned k = 1; k <= 3; ++k) {
    const auto& b = s.variants[1 + k];
    const auto& n = s.variants[4 + k];
    EXPECT_EQ(b.name, "base__seed-" + std::to_string(k));
    EXPECT_EQ(b.replicates, "base");
    EXPECT_EQ(b.replicate, k);
    EXPECT_EQ(b.spec.proto.sweep().seed(), seed0 + k - 1);
    // Ideal sensors: every draw would be the same, so one.
    EXPECT_LE(b.spec.proto.sweep().control_noise_draws(), 1u);
    EXPECT_EQ(n.name, "noisy__seed-" + std::to_string(k));
    EXPECT_EQ(n.spec.proto.sweep().seed(), s.variants[1].spec.proto.sweep().seed() + k - 1);
    EXPECT_EQ(n.spec.proto.sweep().control_noise_draws(), 4u);
    // The variant's own change stays in its replicates.
    EXPECT_EQ(n.spec.noise.vertical_speed_m_s, s.variants[1].spec.noise.vertical_speed_m_s);
  }
}

TEST(Study, AReplicationThatNamesNoVariantOrTooFewSeedsIsRefused) {
  TempDir tmp;
  const std::string head = "base: \"" UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto\"\n";
  EXPECT_NE(error_of(head + "replicate { variant: [\"nope\"] }", tmp).find("replicate.variant: no variant named 'nope'"),
            std::string::npos);
  EXPECT_NE(error_of(head + "replicate { variant: [\"base\"] seeds: 1 }", tmp).find("replicate.seeds: 1 is out of range"),
            std::string::npos);
  EXPECT_NE(error_of(head + "replicate { }", tmp).find("replicate.variant: missing"), std::string::npos);
}

TEST(Study, ReplicatedFindingsCountTheSeedsWhereEachHoldsAboveTheSeedToSeedSpread) {
  // GIVEN the replicated study's noisy replicates, swept in process
  const auto s = load_study(UPDRAFT_TEST_DATA_DIR "/studies/replicated.textproto");
  std::vector<results::SweepResults> results;
  std::vector<const ExperimentSpec*> specs;
  std::atomic<bool> never{false};
  for (const auto& v : s.variants)
    if (v.replicates == "noisy") {
      SweepOutputs outputs;
      run_all_in_process(v.spec, outputs, {}, never, {});
      results.push_back(finish_sweep(v.spec, outputs).results);
      specs.push_back(&v.spec);
    }
  ASSERT_EQ(results.size(), 3u);
  std::vector<const results::SweepResults*> rs;
  for (const auto& r : results) rs.push_back(&r);
  // WHEN their findings are replicated
  const auto f = replicated_findings("noisy", specs, rs);
  // THEN the thresholds are three times the seed-to-seed spread, at least the grid's, and each
  // count is that of the seeds whose summary under them holds
  const double step = specs[0]->proto.sweep().w_eval_step_m_s();
  ASSERT_GT(f.width_sd_m_s, 0.0);  // noisy sensors: the seeds differ
  EXPECT_DOUBLE_EQ(*f.thresholds.spread_m_s, std::max(2 * step, 3 * f.width_sd_m_s));
  EXPECT_DOUBLE_EQ(*f.thresholds.centre_m_s, std::max(0.5 * step, 3 * f.centre_sd_m_s));
  std::size_t varies = 0, asym = 0, width = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const auto z = summarise_zones(*specs[k], results[k], f.thresholds);
    varies += z.varies_with_alpha;
    asym += z.asymmetric;
    width += z.width_near_paper;
    EXPECT_EQ(z.max_width_m_s, f.per_seed[k].max_width_m_s);
  }
  EXPECT_EQ(f.varies_with_alpha, varies);
  EXPECT_EQ(f.asymmetric, asym);
  EXPECT_EQ(f.width_near_paper, width);
  // The width's sd at one alpha, by hand for the first alpha, is part of its mean.
  std::vector<double> w;
  for (std::size_t k = 0; k < 3; ++k) w.push_back(headline_zone(*specs[k], results[k].alpha(0)).width_m_s());
  const double m = (w[0] + w[1] + w[2]) / 3.0;
  const double sd0 = std::sqrt(((w[0] - m) * (w[0] - m) + (w[1] - m) * (w[1] - m) + (w[2] - m) * (w[2] - m)) / 2.0);
  EXPECT_LE(sd0, f.width_sd_m_s * static_cast<double>(results[0].alpha_size()) + 1e-12);
}
