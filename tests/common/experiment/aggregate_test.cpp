#include "experiment/aggregate.h"

#include <gtest/gtest.h>

#include "experiment/sweep.h"

using namespace updraft;
using namespace updraft::experiment;

namespace {

ExperimentSpec small_spec() {
  ExperimentSpec spec = load_experiment(std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/quick.textproto");
  spec.w_eval_m_s = {-0.2, -0.1, 0.0, 0.1, 0.2};
  return spec;
}

}  // namespace

TEST(Aggregate, StatisticsAndZonesOnSyntheticOutputs) {
  // GIVEN four runs' outputs at w = -0.2 ... 0.2: certain far out, unsure near 0,
  // one run wrong at w = 0.1
  const auto spec = small_spec();
  const std::vector<std::vector<double>> outputs{
      {-1.0, -0.90, -0.2, 0.97, 1.0},
      {-1.0, -0.98, -0.4, 0.90, 1.0},
      {-1.0, -0.99, 0.1, -0.10, 1.0},
      {-1.0, -0.97, -0.3, 0.99, 1.0},
  };
  const auto r = aggregate_alpha(spec, 0, outputs);
  ASSERT_EQ(r.margin_size(), 5);
  EXPECT_EQ(r.runs(), 4u);
  // w = -0.2: every output certain and right: delta 0
  EXPECT_DOUBLE_EQ(r.margin(0).delta_mean_pct(), 0.0);
  EXPECT_DOUBLE_EQ(r.margin(0).misclassification_rate(), 0.0);
  // w = 0.1 (t = +1): deltas -3, -10, -110, -1 -> mean -31, median -6.5
  EXPECT_NEAR(r.margin(3).delta_mean_pct(), -31.0, 1e-9);
  EXPECT_NEAR(r.margin(3).delta_p50_pct(), -6.5, 1e-9);
  EXPECT_NEAR(r.margin(3).delta_p5_pct(), -110.0 + 0.15 * 100.0, 1e-9);  // between -110 and -10
  EXPECT_DOUBLE_EQ(r.margin(3).misclassification_rate(), 0.25);
  // w = 0 (t = -1): one run says rising
  EXPECT_DOUBLE_EQ(r.margin(2).misclassification_rate(), 0.25);
  // Median outputs: -1, -0.975, -0.25, 0.935, 1 -> uncertain (> 0.05 off) at 0 and 0.1
  EXPECT_NEAR(r.margin(2).output_median(), -0.25, 1e-12);
  ASSERT_TRUE(r.zone_median().found());
  EXPECT_NEAR(r.zone_median().lo_m_s(), -0.05, 1e-12);
  EXPECT_NEAR(r.zone_median().hi_m_s(), 0.15, 1e-12);
  EXPECT_NEAR(r.zone_median().width_m_s(), 0.2, 1e-12);
  EXPECT_NEAR(r.zone_median().centre_m_s(), 0.05, 1e-12);
  // > 5 % misclassify at 0 and 0.1
  EXPECT_NEAR(r.zone_misclassified().lo_m_s(), -0.05, 1e-12);
  EXPECT_NEAR(r.zone_misclassified().hi_m_s(), 0.15, 1e-12);
}

TEST(Aggregate, ExportedRunIsTheMedianRunAtTheSharpestAlpha) {
  const auto spec = small_spec();
  // alpha 0: wide zones; alpha 1: narrow; runs at alpha 1 have zone widths 0.1, 0.3, 0.2
  const SweepOutputs outputs{
      {{-1, -0.5, 0.0, 0.5, 1}, {-1, -0.5, 0.0, 0.5, 1}, {-1, -0.5, 0.0, 0.5, 1}},
      {{-1, -1, -0.5, 1, 1}, {-1, -0.5, -0.5, 0.5, 1}, {-1, -1, -0.5, 0.5, 1}},
  };
  std::vector<results::AlphaResult> per_alpha{aggregate_alpha(spec, 0, outputs[0]), aggregate_alpha(spec, 1, outputs[1])};
  const RunKey pick = select_export_run(spec, per_alpha, outputs);
  EXPECT_EQ(pick.alpha_index, 1u);
  EXPECT_EQ(pick.run_index, 2u);
}

TEST(AheadAggregation, AlphasAggregatedAsTheirRunsComeInGiveTheBytesOfTheEnd) {
  // GIVEN the quick preset (7 alphas x 8 runs) swept in process, and its outcome at the end
  const ExperimentSpec spec = load_experiment(std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/quick.textproto");
  SweepOutputs outputs;
  const std::atomic<bool> stop{false};
  ASSERT_TRUE(run_all_in_process(spec, outputs, {}, stop, {}));
  const auto at_end = finish_sweep(spec, outputs);
  // WHEN runs come in alpha 6 first, then the others, and each alpha is aggregated once ready
  AheadAggregation ahead(spec);
  EXPECT_EQ(ahead.ready(), std::nullopt);
  for (std::uint32_t r = 0; r < spec.runs(); ++r) {
    EXPECT_EQ(ahead.ready(), std::nullopt) << "alpha 6 is not in before its last run";
    ahead.counted(6);
  }
  ASSERT_EQ(ahead.ready(), std::optional<std::size_t>(6));
  ahead.aggregate(6, outputs[6]);
  EXPECT_EQ(ahead.ready(), std::nullopt);
  EXPECT_EQ(ahead.aggregated(), 1u);
  EXPECT_THROW(ahead.aggregate(2, outputs[2]), std::logic_error) << "alpha 2 has no run in";
  for (std::size_t a = 0; a < 6; ++a) {
    for (std::uint32_t r = 0; r < spec.runs(); ++r) ahead.counted(a);
  }
  EXPECT_THROW(ahead.counted(3), std::logic_error) << "a run more than alpha 3 has";
  ASSERT_EQ(ahead.ready(), std::optional<std::size_t>(0));
  ahead.aggregate(0, outputs[0]);
  ahead.aggregate(4, outputs[4]);
  EXPECT_EQ(ahead.aggregated(), 3u);
  // THEN finishing (the four alphas left aggregated then) gives the same results and model
  const auto finished = ahead.finish(outputs);
  EXPECT_EQ(finished.results.SerializeAsString(), at_end.results.SerializeAsString());
  EXPECT_EQ(finished.model.classifier.neuron.weights(), at_end.model.classifier.neuron.weights());
  EXPECT_EQ(finished.model.classifier.neuron.bias(), at_end.model.classifier.neuron.bias());
  EXPECT_EQ(finished.model.provenance.run_index, at_end.model.provenance.run_index);
  // and what it aggregated ahead is what finish_sweep takes (a wrong count is refused)
  std::vector<results::AlphaResult> one_short;
  for (std::size_t a = 0; a + 1 < spec.alpha_deg.size(); ++a) one_short.push_back(aggregate_alpha(spec, a, outputs[a]));
  EXPECT_THROW(finish_sweep(spec, outputs, one_short), std::invalid_argument);
}
