// The choices the paper leaves open, each an experiment option: input scaling, one network
// per alpha or one pooled over all, the distribution of w, weight initialisation, the order
// of the samples and the zone's definition. Each is checked for what it does, and the
// lock-step sweep, the regenerated model and the exported checkpoint agree bit for bit
// under every one.
#include <google/protobuf/text_format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include "experiment/aggregate.h"
#include "experiment/config.h"
#include "experiment/run.h"
#include "experiment/study.h"
#include "learning/lockstep.h"
#include "support/flown_runs.h"
#include "support/presets.h"
#include "util/error.h"

using namespace updraft;
using namespace updraft::experiment;
using ::testing::HasSubstr;

namespace {

using updraft::test::kPresets;
using updraft::test::quick_with;

std::vector<double> outputs(const ExperimentSpec& spec, const RunKey& key) { return execute_run(spec, key); }

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// Trains runs 0..7 of alpha `a` in one lock-step block and returns run `r`'s outputs.
std::vector<double> in_block(const ExperimentSpec& spec, std::size_t a, std::uint32_t r, learning::Isa isa) {
  const test::FlownRuns flown(spec, a, 8);
  return train_and_evaluate(spec, flown.runs, {8, isa, {}}).at(r);
}

}  // namespace

// --- input scaling ---------------------------------------------------------------------

TEST(Options, RawInputsReachTheNetworkAsMeasured) {
  const auto spec = quick_with("network { input_scaling: RAW }");
  const auto c = regenerate_classifier(spec, {1, 2});
  EXPECT_EQ(c.scaling.mean, Eigen::VectorXd::Zero(c.scaling.mean.size()));
  EXPECT_EQ(c.scaling.scale, Eigen::VectorXd::Ones(c.scaling.scale.size()));
  EXPECT_FALSE(same_bits(outputs(spec, {1, 2}), outputs(quick_with(""), {1, 2})));
}

TEST(Options, MinMaxMapsTheTrainingRangeOntoPlusMinusOne) {
  const auto spec = quick_with("network { input_scaling: MIN_MAX }");
  const RunKey key{1, 2};
  const auto air = generate_air(spec, key, DataSet::kTraining);
  auto x = input_matrix(spec.features, fly(spec, key, DataSet::kTraining, air), air.vertical_m_s.size());
  const auto c = regenerate_classifier(spec, key);
  c.scaling.apply_in_place(x);
  bool some_varies = false;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const double lo = x.row(i).minCoeff(), hi = x.row(i).maxCoeff();
    if (hi == lo) {
      EXPECT_EQ(lo, 0.0) << "a constant input maps to 0, input " << i;
      continue;
    }
    some_varies = true;
    EXPECT_NEAR(lo, -1.0, 1e-12) << i;
    EXPECT_NEAR(hi, 1.0, 1e-12) << i;
  }
  EXPECT_TRUE(some_varies);
}

// --- one network per alpha, or one pooled over all --------------------------------------

TEST(Options, APooledRunTrainsOneNetworkOnEveryAlphaAndIsEvaluatedAtEach) {
  const auto spec = quick_with("training { pooled_alphas: true }");
  // Its training samples are flown at alphas from the whole grid.
  const auto alphas = training_alphas(spec, {0, 3});
  EXPECT_EQ(std::set<std::uint32_t>(alphas.begin(), alphas.end()).size(), spec.alpha_deg.size());
  EXPECT_EQ(alphas, training_alphas(spec, {4, 3})) << "the same samples whatever alpha the run is filed under";
  // Run 3 is the same network at every alpha...
  const auto c0 = regenerate_classifier(spec, {0, 3});
  const auto c4 = regenerate_classifier(spec, {4, 3});
  EXPECT_EQ(c0.neuron.weights(), c4.neuron.weights());
  EXPECT_EQ(c0.neuron.bias(), c4.neuron.bias());
  EXPECT_EQ(c0.scaling.mean, c4.scaling.mean);
  // ... evaluated on each alpha's own control set.
  EXPECT_FALSE(same_bits(outputs(spec, {0, 3}), outputs(spec, {4, 3})));
  // Per alpha (the default), the networks differ.
  const auto p0 = regenerate_classifier(quick_with(""), {0, 3});
  const auto p4 = regenerate_classifier(quick_with(""), {4, 3});
  EXPECT_NE(p0.neuron.weights(), p4.neuron.weights());
  // Unpooled, every sample of a run is at its own alpha.
  const auto own = training_alphas(quick_with(""), {4, 3});
  EXPECT_EQ(std::set<std::uint32_t>(own.begin(), own.end()), std::set<std::uint32_t>{4});
}

// --- the distribution of w ---------------------------------------------------------------

TEST(Options, NormalWIsCentredSpreadAndWithinTheRange) {
  const auto spec = quick_with("training { w_distribution: NORMAL w_mean_m_s: -0.5 w_sd_m_s: 0.5 dataset_size: 20000 }");
  const auto w = generate_air(spec, {0, 0}, DataSet::kTraining).vertical_m_s;
  double sum = 0, sq = 0;
  for (double v : w) {
    ASSERT_GE(v, spec.proto.training().w_min_m_s());
    ASSERT_LE(v, spec.proto.training().w_max_m_s());
    sum += v;
  }
  const double mean = sum / static_cast<double>(w.size());
  for (double v : w) sq += (v - mean) * (v - mean);
  EXPECT_NEAR(mean, -0.5, 0.02);
  EXPECT_NEAR(std::sqrt(sq / static_cast<double>(w.size())), 0.5, 0.03);  // truncation at +-2 m/s hardly bites
}

TEST(Options, NormalWDefaultsToTheMiddleAndAQuarterOfTheRange) {
  const auto spec = quick_with("training { w_distribution: NORMAL }");
  const auto& tr = spec.proto.training();
  EXPECT_DOUBLE_EQ(tr.w_mean_m_s(), 0.5 * (tr.w_min_m_s() + tr.w_max_m_s()));
  EXPECT_DOUBLE_EQ(tr.w_sd_m_s(), 0.25 * (tr.w_max_m_s() - tr.w_min_m_s()));
  EXPECT_THAT([] { quick_with("training { w_sd_m_s: 1 }"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("training.w_sd_m_s: is for w_distribution: NORMAL only")));
  EXPECT_THAT([] { quick_with("training { w_distribution: NORMAL w_mean_m_s: 3 }"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("training.w_mean_m_s: 3 is out of range")));
}

// --- weight initialisation ----------------------------------------------------------------

TEST(Options, EachInitialisationDrawsWhatItSays) {
  Rng rng(1);
  learning::TanhNeuron zero(64), normal(64), glorot(64);
  zero.randomise(rng, 0.1, learning::WeightInit::kZero);
  EXPECT_EQ(zero.weights(), Eigen::VectorXd::Zero(64));
  EXPECT_EQ(zero.bias(), 0.0);
  normal.randomise(rng, 0.1, learning::WeightInit::kNormal);
  EXPECT_GT(normal.weights().cwiseAbs().maxCoeff(), 0.1) << "a normal's tails pass its sd";
  EXPECT_NEAR(std::sqrt(normal.weights().squaredNorm() / 64), 0.1, 0.03);
  glorot.randomise(rng, 0.1, learning::WeightInit::kGlorotUniform);
  const double limit = std::sqrt(6.0 / 65.0);
  EXPECT_LE(glorot.weights().cwiseAbs().maxCoeff(), limit);
  EXPECT_GT(glorot.weights().cwiseAbs().maxCoeff(), 0.5 * limit);
  EXPECT_EQ(glorot.bias(), 0.0);
}

TEST(Options, ZeroWeightsStillLearnWithOneNeuronButAreRefusedWithAHiddenLayer) {
  const auto spec = quick_with("network { init: ZERO }");
  const auto y = outputs(spec, {3, 0});
  EXPECT_LT(y.front(), -0.5);  // -2 m/s: sinking
  EXPECT_GT(y.back(), 0.5);    // +2 m/s: rising
  EXPECT_THAT([] { quick_with("network { init: ZERO hidden_units: 4 }"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("network.init: ZERO leaves every hidden unit the same")));
}

// --- the order of the samples ---------------------------------------------------------------

TEST(Options, SamplesAsDrawnAreVisitedInTheSameOrderEveryEpoch) {
  const auto order = learning::epoch_order(5, 3, 4, false);
  EXPECT_EQ(order, (std::vector<std::uint32_t>{0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3}));
  const auto spec = quick_with("training { sample_order: AS_DRAWN }");
  EXPECT_FALSE(same_bits(outputs(spec, {2, 1}), outputs(quick_with(""), {2, 1})));
}

// --- the zone's definition -------------------------------------------------------------------

TEST(Options, TheFourZoneDefinitionsReadTheRunsTheirOwnWay) {
  // GIVEN 20 runs over a grid w = -0.2 ... 0.2 whose outputs are certain (+-1) but at w = -0.1,
  // where the median is uncertain, at w = 0.1 where only 2 runs of 20 are off (the band
  // sees them, the median does not), and at w = 0.2 where 3 runs give the wrong sign
  // (misclassified above 5 %, and the mean is dragged off)
  auto spec = quick_with("sweep { w_eval_min_m_s: -0.2 w_eval_max_m_s: 0.2 w_eval_step_m_s: 0.1 }");
  ASSERT_EQ(spec.w_eval_m_s.size(), 5u);
  std::vector<std::vector<double>> runs(20, {-1.0, -1.0, -1.0, 1.0, 1.0});
  for (int k = 0; k < 20; ++k) runs[k][1] = k < 12 ? -0.5 : -1.0;  // w = -0.1: median uncertain
  runs[0][3] = 0.5;                                                   // w = 0.1: two runs off
  runs[1][3] = 0.6;
  for (int k = 0; k < 3; ++k) runs[10 + k][4] = -1.0;                 // w = 0.2: three runs wrong
  const auto a = aggregate_alpha(spec, 0, runs);
  // THEN each zone is the hull of where its own statistic says "uncertain" (each grid point
  // standing for half a step either side)
  auto hull = [](const results::Zone& z) { return std::pair{std::round(z.lo_m_s() * 100), std::round(z.hi_m_s() * 100)}; };
  EXPECT_EQ(hull(a.zone_median()), std::pair(-15.0, -5.0));
  EXPECT_EQ(hull(a.zone_band()), std::pair(-15.0, 25.0));
  EXPECT_EQ(hull(a.zone_mean()), std::pair(-15.0, 25.0));  // the mean at 0.2: (17 - 3) / 20 = 0.7
  EXPECT_EQ(hull(a.zone_misclassified()), std::pair(15.0, 25.0));
  // AND the experiment's definition picks the headline one
  EXPECT_EQ(&headline_zone(spec, a), &a.zone_median());
  spec.proto.mutable_sweep()->set_zone_definition(config::Sweep::BAND_UNCERTAIN);
  EXPECT_EQ(&headline_zone(spec, a), &a.zone_band());
  spec.proto.mutable_sweep()->set_zone_definition(config::Sweep::MISCLASSIFIED);
  EXPECT_EQ(&headline_zone(spec, a), &a.zone_misclassified());
  spec.proto.mutable_sweep()->set_zone_definition(config::Sweep::MEAN_UNCERTAIN);
  EXPECT_EQ(&headline_zone(spec, a), &a.zone_mean());
}

TEST(Options, AnEnumNumberOutsideItsListIsRefusedByName) {
  EXPECT_THAT([] { quick_with("sweep { zone_definition: 9 }"); },
              ::testing::ThrowsMessage<InputError>(
                  HasSubstr("sweep.zone_definition: 9 is not one of MEDIAN_UNCERTAIN, MEAN_UNCERTAIN, BAND_UNCERTAIN, MISCLASSIFIED")));
}

// --- bit for bit under every option ------------------------------------------------------------

class EveryOption : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryOption, TheLockStepBlockAndTheRegeneratedModelGiveTheSameBits) {
  const auto spec = quick_with(GetParam());
  for (const auto isa : {learning::Isa::kPortable, learning::Isa::kScalarFma, learning::Isa::kAvx2, learning::Isa::kAvx512}) {
    if (!learning::isa_supported(isa)) continue;
    const auto control_flown = control_flight(spec, 2);
    const auto y = in_block(spec, 2, 5, isa);
    const auto alone = evaluate_run(regenerate_classifier(spec, {2, 5}), control_flown, spec.w_eval_m_s.size());
    EXPECT_TRUE(same_bits(y, alone)) << learning::isa_name(isa);
    EXPECT_TRUE(same_bits(execute_run(spec, {2, 5}), y));
  }
}

INSTANTIATE_TEST_SUITE_P(Options, EveryOption,
                         ::testing::Values("network { input_scaling: RAW }", "network { input_scaling: MIN_MAX }",
                                           "training { pooled_alphas: true }", "training { w_distribution: NORMAL }",
                                           "network { init: NORMAL }", "network { init: GLOROT_UNIFORM }",
                                           "network { init: ZERO }", "training { sample_order: AS_DRAWN }",
                                           "sensors { vertical_speed_noise_m_s: 0.1 } training { pooled_alphas: true }"));
