#include "experiment/run.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "experiment/sweep.h"
#include "support/flown_runs.h"
#include "learning/metrics.h"

using namespace updraft;
using namespace updraft::experiment;

namespace {

const ExperimentSpec& quick() {
  static const ExperimentSpec spec =
      load_experiment(std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/quick.textproto");
  return spec;
}

}  // namespace

TEST(Run, SameKeySameNumbersWhateverRanBefore) {
  const auto& spec = quick();
  const auto first = execute_run(spec, {2, 3});
  (void)execute_run(spec, {0, 0});
  (void)execute_run(spec, {5, 7});
  EXPECT_EQ(execute_run(spec, {2, 3}), first);
}

TEST(Run, OtherRunsOtherRandomness) {
  const auto& spec = quick();
  const auto w = [&](RunKey k) { return generate_air(spec, k, DataSet::kTraining).vertical_m_s; };
  EXPECT_NE(w({2, 3}), w({2, 4}));
  EXPECT_NE(w({2, 3}), w({3, 3}));
  EXPECT_NE(run_stream_seed(spec, {0, 0}, "weights"), run_stream_seed(spec, {0, 0}, "order"));
}

TEST(Run, SeedDependsOnAlphaValueNotItsIndex) {
  // The same alpha in a grid that starts elsewhere gets the same streams.
  ExperimentSpec shifted = quick();
  shifted.alpha_deg.erase(shifted.alpha_deg.begin());
  EXPECT_EQ(run_stream_seed(quick(), {1, 4}, "weights"), run_stream_seed(shifted, {0, 4}, "weights"));
}

TEST(Run, TrainingDataFollowsTheTrainingRange) {
  const auto& spec = quick();
  const auto w = generate_air(spec, {0, 0}, DataSet::kTraining).vertical_m_s;
  ASSERT_EQ(w.size(), spec.proto.training().dataset_size());
  for (double v : w) {
    EXPECT_GE(v, spec.proto.training().w_min_m_s());
    EXPECT_LT(v, spec.proto.training().w_max_m_s());
  }
  EXPECT_EQ(generate_air(spec, {0, 0}, DataSet::kControl).vertical_m_s, spec.w_eval_m_s);
  EXPECT_EQ(generate_air(spec, {0, 5}, DataSet::kControl).vertical_m_s, spec.w_eval_m_s);
}

TEST(Run, ATrainedNetworkSeparatesStrongLiftFromStrongSink) {
  const auto& spec = quick();
  const auto y = execute_run(spec, {1, 0});
  ASSERT_EQ(y.size(), spec.w_eval_m_s.size());
  EXPECT_LT(y.front(), -0.95);  // w = -2 m/s
  EXPECT_GT(y.back(), 0.95);    // w = +2 m/s
  int wrong = 0;
  for (std::size_t j = 0; j < y.size(); ++j) {
    if (std::abs(spec.w_eval_m_s[j]) > 0.3) wrong += learning::misclassified(y[j], learning::target_for(spec.w_eval_m_s[j]));
  }
  EXPECT_EQ(wrong, 0);
}

TEST(Run, FlownDataNeverCarriesTheTruthWithNoisySensors) {
  ExperimentSpec spec = quick();
  spec.noise.vertical_speed_m_s = 0.1;
  const AirSet air{{0.5}, {0.0}};
  const auto flown = fly(spec, {0, 0}, DataSet::kTraining, air);
  ASSERT_EQ(flown.size(), spec.features.window);
  EXPECT_NE(flown[0].vertical_speed_m_s, flown[1].vertical_speed_m_s);
}

TEST(Run, TheRegeneratedModelComputesExactlyTheSweepsOutputs) {
  // The exported model (and so the live detector, which runs it) gives the same bits as the
  // lock-step sweep for that run, whatever block the run was trained in.
  const auto& spec = quick();
  const RunKey key{3, 5};
  const auto control_flown = control_flight(spec, key.alpha_index);
  const test::FlownRuns flown(spec, key.alpha_index, 8);
  const auto& runs = flown.runs;
  const auto in_block = train_and_evaluate(spec, runs, {8, std::nullopt, {}});
  const auto alone = evaluate_run(regenerate_classifier(spec, key), control_flown, spec.w_eval_m_s.size());
  ASSERT_EQ(alone.size(), in_block[5].size());
  EXPECT_EQ(0, std::memcmp(alone.data(), in_block[5].data(), alone.size() * sizeof(double)));
  EXPECT_EQ(execute_run(spec, key), in_block[5]);
}

TEST(Run, ACallAskedToStopBetweenLaneGroupsReturnsTheGroupsBeforeItBitForBit) {
  // GIVEN 5 runs of one alpha, trained 2 lanes at a time (groups of 2, 2 and 1)
  const auto& spec = quick();
  const std::size_t alpha = 2;
  const test::FlownRuns flown(spec, alpha, 5);
  const auto& runs = flown.runs;
  // WHEN one call goes on through two groups and is told to stop before the third
  int asked = 0;
  const auto stopped = train_and_evaluate(spec, runs, {2, std::nullopt, [&] { return ++asked <= 2; }});
  const auto whole = train_and_evaluate(spec, runs, {2, std::nullopt, {}});
  // THEN it asked before each group, and returns the first two groups' runs, each with the
  // bits of the whole call
  EXPECT_EQ(asked, 3);
  ASSERT_EQ(whole.size(), 5u);
  ASSERT_EQ(stopped.size(), 4u);
  for (std::size_t i = 0; i < stopped.size(); ++i) EXPECT_EQ(stopped[i], whole[i]) << "run " << i;
  EXPECT_EQ(whole[4], execute_run(spec, {alpha, 4}));
}

TEST(Run, AHiddenLayerTrainsRunByRunAndItsExportComputesTheSweepsOutputs) {
  // GIVEN the quick preset with the paper's "more complex network": 4 hidden tanh units
  std::ifstream in(std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments/quick.textproto");
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  s.replace(s.find("network {"), 9, "network {\n  hidden_units: 4");
  const auto spec = parse_experiment(s, "quick+mlp", std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments");
  ASSERT_EQ(spec.proto.network().hidden_units(), 4u);
  const RunKey key{2, 1};
  // WHEN one run is trained in a group and alone
  const auto control_flown = control_flight(spec, key.alpha_index);
  const test::FlownRuns flown(spec, key.alpha_index, 3);
  const auto& runs = flown.runs;
  const auto grouped = train_and_evaluate(spec, runs);
  const auto c = regenerate_classifier(spec, key);
  // THEN the exported network is the hidden-layer one and gives the sweep's bits
  ASSERT_TRUE(c.mlp);
  EXPECT_EQ(c.mlp->hidden(), 4);
  EXPECT_EQ(c.mlp->inputs(), static_cast<Eigen::Index>(spec.features.input_count()));
  EXPECT_EQ(evaluate_run(c, control_flown, spec.w_eval_m_s.size()), grouped[1]);
  EXPECT_EQ(execute_run(spec, key), grouped[1]);
  // It learned the task: sinking at -2 m/s, rising at +2 m/s (the grid's ends).
  EXPECT_LT(grouped[1].front(), -0.5);
  EXPECT_GT(grouped[1].back(), 0.5);
  // And it is not the single neuron's answer.
  EXPECT_NE(execute_run(quick(), key), grouped[1]);
  // AND a call told to stop before its second run returns the first alone, with its bits
  int asked = 0;
  const auto stopped = train_and_evaluate(spec, runs, {8, std::nullopt, [&] { return ++asked <= 1; }});
  EXPECT_EQ(asked, 2);
  ASSERT_EQ(stopped.size(), 1u);
  EXPECT_EQ(stopped[0], grouped[0]);
}
