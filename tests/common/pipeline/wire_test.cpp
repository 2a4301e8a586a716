// The wire checks and conversions of sweep samples against a plan of two experiments swept
// together: plan-wide alpha indices, one variant per sample, that variant's shapes, and the
// same air and flight bits as the variant swept alone. No DDS traffic.
#include "pipeline/wire.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <google/protobuf/text_format.h>

#include <cstring>

#include "pipeline/service.h"
#include "util/error.h"
#include "support/paths.h"

namespace {

namespace dds = updraft::dds;
namespace pipeline = updraft::pipeline;
namespace sweep = updraft::sweep;
namespace experiment = updraft::experiment;
using updraft::InputError;
using ::testing::HasSubstr;

using updraft::test::kQuick;
const std::string kInstance = "0123456789abcdef01234567";

/// GIVEN the quick preset (7 alphas x 8 runs, window 8, training w in +-2 m/s, grid step
/// 0.05 m/s) and a variant of it with another shape everywhere (vertical speed alone over 4
/// samples, 5 runs, training w in -3 ... 1 m/s, grid step 0.1 m/s), swept together:
/// plan-wide alphas 0 ... 6 | 7 ... 13.
experiment::SweepPlan plan_of_two() {
  const auto quick = experiment::load_experiment(kQuick);
  auto proto = quick.proto;
  proto.mutable_features()->clear_feature();
  proto.mutable_features()->add_feature(updraft::config::VERTICAL_SPEED);
  proto.mutable_features()->set_window(4);
  proto.mutable_sweep()->set_runs(5);
  proto.mutable_sweep()->set_w_eval_step_m_s(0.1);
  proto.mutable_training()->set_w_min_m_s(-3.0);
  proto.mutable_training()->set_w_max_m_s(1.0);
  std::string text;
  google::protobuf::TextFormat::PrintToString(proto, &text);
  std::vector<experiment::ExperimentSpec> specs{experiment::load_experiment(kQuick),
                                                experiment::parse_experiment(text, "/x/vy-only.textproto",
                                                                             UPDRAFT_SOURCE_DIR "/deploy/experiments")};
  return experiment::SweepPlan(std::move(specs));
}

experiment::SweepPlan plan_of_one(const experiment::ExperimentSpec& spec) { return experiment::SweepPlan({spec}); }

sweep::WorkOrder order(const std::vector<std::pair<unsigned, unsigned>>& runs, std::vector<std::uint32_t> control,
                       const std::string& sweep_id) {
  sweep::WorkOrder o;
  o.sweep_id(sweep_id);
  for (auto* id : {&o.route().farm(), &o.route().atmosphere(), &o.route().glider(), &o.route().worker()}) *id = kInstance;
  o.order_id(1);
  for (auto [a, r] : runs) {
    sweep::RunRef ref;
    ref.alpha_index(a);
    ref.run_index(r);
    o.runs().push_back(ref);
  }
  o.control_alphas(std::move(control));
  return o;
}

sweep::AirBatch air_for(const sweep::WorkOrder& o, const experiment::SweepPlan& plan) {
  sweep::AirBatch b;
  b.sweep_id(o.sweep_id());
  b.route(o.route());
  b.order_id(o.order_id());
  b.runs(o.runs());
  b.control_alphas(o.control_alphas());
  pipeline::fill_air(b, plan);
  return b;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(SweepPlan, AlphasCountOverTheVariantsInOrder) {
  const auto plan = plan_of_two();
  EXPECT_EQ(plan.size(), 2u);
  EXPECT_EQ(plan.name(0), "quick");
  EXPECT_EQ(plan.name(1), "vy-only");
  EXPECT_EQ(plan.alphas(), 14u);
  EXPECT_EQ(plan.first_alpha(1), 7u);
  EXPECT_EQ(plan.variant_of(6), 0u);
  EXPECT_EQ(plan.variant_of(7), 1u);
  EXPECT_EQ(plan.local({9, 3}), (experiment::RunKey{2, 3}));
  EXPECT_EQ(plan.global(1, {2, 3}), (experiment::RunKey{9, 3}));
  EXPECT_EQ(plan.total_runs(), 56u + 35u);
  EXPECT_EQ(experiment::variant_out_dir(plan, 1, "out/s", true), "out/s/vy-only");
  EXPECT_EQ(experiment::variant_out_dir(plan_of_one(plan.variant(0)), 0, "out/q", false), "out/q");
  EXPECT_EQ(experiment::variant_out_dir(plan_of_one(plan.variant(1)), 0, "out/s", true), "out/s/vy-only");
  EXPECT_THROW(experiment::variant_out_dir(plan, 0, "out/s", false), std::invalid_argument);
}

TEST(SweepPlan, TwoExperimentsOfOneNameAreRefused) {
  const auto spec = experiment::load_experiment(kQuick);
  try {
    experiment::SweepPlan({spec, spec});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("two experiments of one sweep named quick"));
  }
}

TEST(SweepPlan, ASweepIdNamesTheWholePlan) {
  const auto plan = plan_of_two();
  const auto one = plan_of_one(plan.variant(0));
  EXPECT_EQ(pipeline::sweep_id_of(one), pipeline::sweep_id_of(plan.variant(0))) << "a plan of one keeps its experiment's id";
  EXPECT_NE(pipeline::sweep_id_of(plan), pipeline::sweep_id_of(one));
  EXPECT_NE(pipeline::sweep_id_of(plan), pipeline::sweep_id_of(plan_of_one(plan.variant(1))));
}

TEST(WireChecks, AnOrderOfOneVariantPassesOneMixingTwoIsRefused) {
  const auto plan = plan_of_two();
  const std::string id = pipeline::sweep_id_of(plan);
  EXPECT_EQ(pipeline::check(order({{7, 0}, {13, 4}}, {7, 13}, id), plan, id, kInstance), std::nullopt);
  EXPECT_EQ(pipeline::check(order({{6, 7}}, {6}, id), plan, id, kInstance), std::nullopt);
  const auto runs = pipeline::check(order({{13, 5}}, {}, id), plan, id, kInstance);
  ASSERT_TRUE(runs) << "variant 1 has 5 runs per alpha, not variant 0's 8";
  EXPECT_THAT(*runs, HasSubstr("runs[0].run_index 5 out of range (0 ... 4)"));
  const auto twice = pipeline::check(order({{7, 0}}, {7, 7}, id), plan, id, kInstance);
  ASSERT_TRUE(twice);
  EXPECT_THAT(*twice, HasSubstr("control_alphas[1] = 7 repeats control_alphas[0]"));
  const auto mixed = pipeline::check(order({{6, 7}, {7, 0}}, {}, id), plan, id, kInstance);
  ASSERT_TRUE(mixed);
  EXPECT_THAT(*mixed, HasSubstr("runs[1] is of variant 1 (vy-only), runs[0] of 0 (quick)"));
  const auto control = pipeline::check(order({{7, 0}}, {6}, id), plan, id, kInstance);
  ASSERT_TRUE(control);
  EXPECT_THAT(*control, HasSubstr("control_alphas[0] = 6 out of range (7 ... 13, the runs' variant vy-only)"));
  const auto beyond = pipeline::check(order({{14, 0}}, {}, id), plan, id, kInstance);
  ASSERT_TRUE(beyond);
  EXPECT_THAT(*beyond, HasSubstr("runs[0].alpha_index 14 out of range (0 ... 13)"));
}

TEST(WireChecks, AVariantsAirAndFlightAreItsOwnBitsAndShapes) {
  const auto plan = plan_of_two();
  const auto alone = plan_of_one(plan.variant(1));
  const std::string id = pipeline::sweep_id_of(plan);
  // WHEN variant 1's runs (2, 3) and (4, 0) and its control set at alpha 2 go over the plan
  const auto o = order({{9, 3}, {11, 0}}, {9}, id);
  const auto air = air_for(o, plan);
  // THEN the air is what the variant swept alone gives at its own keys
  const auto air_alone = air_for(order({{2, 3}, {4, 0}}, {2}, pipeline::sweep_id_of(alone)), alone);
  const auto quick = plan_of_one(plan.variant(0));
  const auto air_of_quick = air_for(order({{2, 3}, {4, 0}}, {2}, pipeline::sweep_id_of(quick)), quick);
  ASSERT_FALSE(same_bits(air_alone.vertical_air_m_s(), air_of_quick.vertical_air_m_s())) << "the variants' air must differ";
  EXPECT_TRUE(same_bits(air.vertical_air_m_s(), air_alone.vertical_air_m_s()));
  EXPECT_TRUE(same_bits(air.horizontal_air_m_s(), air_alone.horizontal_air_m_s()));
  EXPECT_EQ(pipeline::check(air, plan, id, kInstance), std::nullopt);
  // ... and so is what the aircraft measures through it, in the variant's window of 4
  sweep::FlightStateBatch flight, flight_alone;
  flight.sweep_id(id);
  flight.route(o.route());
  flight.runs(o.runs());
  flight.control_alphas(o.control_alphas());
  pipeline::fill_flight(flight, air, plan);
  pipeline::fill_flight(flight_alone, air_alone, alone);
  EXPECT_EQ(flight.window(), 4u);
  EXPECT_TRUE(same_bits(flight.vertical_speed_m_s(), flight_alone.vertical_speed_m_s()));
  EXPECT_TRUE(same_bits(flight.teacher_vertical_air_m_s(), flight_alone.teacher_vertical_air_m_s()));
  EXPECT_EQ(pipeline::check(flight, plan, id, kInstance), std::nullopt);
  // A batch in variant 0's window, but naming variant 1's runs, is refused.
  flight.window(8);
  const auto refused = pipeline::check(flight, plan, id, kInstance);
  ASSERT_TRUE(refused);
  EXPECT_THAT(*refused, HasSubstr("window 8 (the experiment's is 4)"));
  // Results are of the variant's grid (41 points at 0.1 m/s, not quick's 81).
  sweep::RunResults results;
  results.sweep_id(id);
  results.route(o.route());
  results.runs(o.runs());
  results.grid_points(41);
  results.outputs(std::vector<double>(2 * 41, 0.5));
  EXPECT_EQ(pipeline::check(results, plan, id, kInstance), std::nullopt);
  results.grid_points(81);
  results.outputs(std::vector<double>(2 * 81, 0.5));
  const auto grid = pipeline::check(results, plan, id, kInstance);
  ASSERT_TRUE(grid);
  EXPECT_THAT(*grid, HasSubstr("grid_points 81, the experiment's runs give 41"));
}

TEST(WireChecks, AWorkerTakesOverAFlightBatchsArraysAndViewsEachRunAndControlSetInPlace) {
  // GIVEN a checked flight-state batch of two runs of alpha 3 and the control sets of alphas 3
  // and 5 (quick: ideal sensors, one state per sample)
  const auto plan = plan_of_one(experiment::load_experiment(kQuick));
  const auto& spec = plan.variant(0);
  const std::string id = pipeline::sweep_id_of(plan);
  const auto o = order({{3, 1}, {3, 6}}, {3, 5}, id);
  const auto air = air_for(o, plan);
  sweep::FlightStateBatch b;
  b.sweep_id(id);
  b.route(o.route());
  b.order_id(o.order_id());
  b.runs(o.runs());
  b.control_alphas(o.control_alphas());
  pipeline::fill_flight(b, air, plan);
  ASSERT_EQ(pipeline::check(b, plan, id, kInstance), std::nullopt);
  const double* airspeed = b.airspeed_m_s().data();
  // WHEN the worker takes it in
  const auto d = pipeline::order_data_of(std::move(b));
  // THEN its arrays were moved, not copied, and each view is that run's or set's own flight
  EXPECT_EQ(d.buffers->states.column[0].data(), airspeed);
  EXPECT_TRUE(b.airspeed_m_s().empty());
  ASSERT_EQ(d.runs.size(), 2u);
  ASSERT_EQ(d.flown.size(), 2u);
  ASSERT_EQ(d.control.size(), 2u);
  const std::size_t ts = experiment::air_samples(spec, experiment::DataSet::kTraining);
  EXPECT_EQ(d.training_samples, ts);
  const auto same_states = [](const experiment::FlightView& v, const std::vector<updraft::physics::FlightMeasurement>& m) {
    if (v.states != m.size()) return false;
    for (std::size_t i = 0; i < m.size(); ++i) {
      const auto got = v.measurement(i);
      if (std::memcmp(&got, &m[i], sizeof got) != 0) return false;
    }
    return true;
  };
  for (std::size_t i = 0; i < 2; ++i) {
    const auto truth = experiment::generate_air(spec, d.runs[i], experiment::DataSet::kTraining);
    EXPECT_EQ(std::memcmp(d.teacher_m_s[i], truth.vertical_m_s.data(), ts * sizeof(double)), 0) << "run " << i;
    EXPECT_TRUE(same_states(d.flown[i], experiment::fly(spec, d.runs[i], experiment::DataSet::kTraining, truth))) << "run " << i;
  }
  EXPECT_FALSE(same_states(d.flown[0], experiment::fly(spec, d.runs[1], experiment::DataSet::kTraining,
                                                       experiment::generate_air(spec, d.runs[1], experiment::DataSet::kTraining))));
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_EQ(d.control[j].first, o.control_alphas()[j]);
    EXPECT_TRUE(same_states(d.control[j].second, experiment::control_flight(spec, o.control_alphas()[j]))) << "control " << j;
  }
}

}  // namespace
