// The stages' model code for one order, and the column layout the kernel reads in place.
#include "experiment/order.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>

#include "learning/features.h"
#include "support/presets.h"

using namespace updraft;
using namespace updraft::experiment;

namespace {

using updraft::test::quick_with;

bool same_bits(const std::vector<double>& a, const double* b) { return std::memcmp(a.data(), b, a.size() * sizeof(double)) == 0; }

/// Every quantity of every state of `flown` against the view, bit for bit.
void expect_same_states(const std::vector<physics::FlightMeasurement>& flown, const FlightView& v) {
  ASSERT_EQ(v.states, flown.size());
  for (std::size_t i = 0; i < flown.size(); ++i) {
    const auto m = v.measurement(i);
    ASSERT_EQ(std::memcmp(&m, &flown[i], sizeof m), 0) << "state " << i;
  }
}

/// Two variants, ideal and noisy sensors: plan-wide alphas 0..n-1 are the first's.
SweepPlan two_variants() {
  return SweepPlan({quick_with("", "ideal"), quick_with("sensors { airspeed_noise_m_s: 0.5 vertical_speed_noise_m_s: 0.2 }", "noisy")});
}

}  // namespace

TEST(FlightColumns, AVectorOfMeasurementsIsViewedInPlaceColumnByColumn) {
  std::vector<physics::FlightMeasurement> m(3);
  for (std::size_t i = 0; i < m.size(); ++i) {
    m[i] = {1.0 + i, 2.0 + i, 3.0 + i, 4.0 + i, 5.0 + i, 6.0 + i, 7.0 + i, 8.0 + i};
  }
  const auto v = FlightView::of(m);
  EXPECT_EQ(v.states, 3u);
  EXPECT_EQ(v.at(column_of(learning::Feature::kVerticalSpeed), 2), 6.0);
  EXPECT_EQ(v.at(column_of(learning::Feature::kFlightPathAngle), 1), 9.0);
  EXPECT_EQ(v.rows(1, 2).at(column_of(learning::Feature::kAirspeed), 0), 2.0);
  EXPECT_THROW((void)v.rows(2, 2), std::out_of_range);
  const auto t = FlightTable::copy_of(v.rows(1, 2));
  EXPECT_EQ(t.column[column_of(learning::Feature::kLiftToDrag)], (std::vector<double>{7.0, 8.0}));
  expect_same_states({m[1], m[2]}, t.view());
}

TEST(Order, TheAirOfAnOrderIsEachDataSetsAirOneAfterAnother) {
  // GIVEN an order of two runs of the second variant, with one control set
  const auto plan = two_variants();
  const std::uint32_t first = static_cast<std::uint32_t>(plan.variant(0).alpha_deg.size());
  const std::vector<RunKey> runs{{first + 2, 3}, {first + 2, 4}};
  const std::vector<std::uint32_t> control{first + 2};
  const auto layout = order_layout(plan, runs, control);
  const auto& spec = plan.variant(1);
  ASSERT_EQ(layout.per_sample, spec.features.window) << "noisy sensors: one state per window step";
  // WHEN the atmosphere's stage computes it
  std::vector<double> w(layout.air_samples()), h(layout.air_samples());
  order_air(plan, runs, control, w.data(), h.data());
  // THEN each data set is the one generate_air gives for its variant's own key
  const auto a0 = generate_air(spec, {2, 3}, DataSet::kTraining);
  const auto a1 = generate_air(spec, {2, 4}, DataSet::kTraining);
  const auto c = generate_air(spec, {2, 0}, DataSet::kControl);
  EXPECT_TRUE(same_bits(a0.vertical_m_s, w.data() + layout.run_from(0)));
  EXPECT_TRUE(same_bits(a1.vertical_m_s, w.data() + layout.run_from(1)));
  EXPECT_TRUE(same_bits(c.vertical_m_s, w.data() + layout.control_from(0)));
  EXPECT_TRUE(same_bits(a1.horizontal_m_s, h.data() + layout.run_from(1)));
  EXPECT_FALSE(same_bits(a0.vertical_m_s, w.data() + layout.run_from(1)));
}

TEST(Order, TheGliderFliesEachDataSetAsFlyDoesAloneIntoTheColumns) {
  for (std::size_t variant : {0, 1}) {
    // GIVEN an order of three runs and two control sets, its air computed
    const auto plan = two_variants();
    const std::uint32_t base = variant == 0 ? 0 : static_cast<std::uint32_t>(plan.variant(0).alpha_deg.size());
    const std::vector<RunKey> runs{{base + 1, 0}, {base + 1, 7}, {base + 4, 2}};
    const std::vector<std::uint32_t> control{base + 4, base + 1};
    const auto layout = order_layout(plan, runs, control);
    std::vector<double> w(layout.air_samples()), h(layout.air_samples());
    order_air(plan, runs, control, w.data(), h.data());
    // WHEN the glider's stage flies it into columns
    FlightTable table;
    table.resize(layout.states());
    order_flight(plan, runs, control, w.data(), h.data(), table.out());
    // THEN each data set's rows are fly()'s measurements of that set alone
    const auto& spec = plan.variant(variant);
    const auto all = table.view();
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const auto key = plan.local(runs[i]);
      expect_same_states(fly(spec, key, DataSet::kTraining, generate_air(spec, key, DataSet::kTraining)),
                         all.rows(layout.run_from(i) * layout.per_sample, layout.training_samples * layout.per_sample));
    }
    for (std::size_t j = 0; j < control.size(); ++j) {
      expect_same_states(control_flight(spec, plan.local({control[j], 0}).alpha_index),
                         all.rows(layout.control_from(j) * layout.per_sample, layout.control_samples * layout.per_sample));
    }
    // ... and the inputs read from the columns are each sample's window of measurements, as
    // learning::fill_inputs lays one out (with ideal sensors one state stands for the window)
    const auto key = plan.local(runs[1]);
    const auto flown = fly(spec, key, DataSet::kTraining, generate_air(spec, key, DataSet::kTraining));
    const auto from_columns = input_matrix(
        spec.features, all.rows(layout.run_from(1) * layout.per_sample, layout.training_samples * layout.per_sample),
        layout.training_samples);
    ASSERT_EQ(static_cast<std::size_t>(from_columns.cols()), layout.training_samples);
    Eigen::VectorXd expected(static_cast<Eigen::Index>(spec.features.input_count()));
    for (std::size_t i = 0; i < layout.training_samples; ++i) {
      std::vector<physics::FlightMeasurement> window(flown.begin() + static_cast<long>(i * layout.per_sample),
                                                     flown.begin() + static_cast<long>((i + 1) * layout.per_sample));
      window.resize(spec.features.window, window.front());
      learning::fill_inputs(spec.features, window.data(), expected);
      ASSERT_TRUE(from_columns.col(static_cast<Eigen::Index>(i)) == expected) << "variant " << variant << ", sample " << i;
    }
  }
}

TEST(Order, AnOrderOfSeveralExperimentsOrColumnsOfTheWrongSizeAreRefused) {
  const auto plan = two_variants();
  const std::uint32_t first = static_cast<std::uint32_t>(plan.variant(0).alpha_deg.size());
  EXPECT_THROW((void)order_layout(plan, {{0, 0}, {first, 0}}, {}), std::invalid_argument);
  EXPECT_THROW((void)order_layout(plan, {{0, 0}}, {first}), std::invalid_argument);
  EXPECT_THROW((void)order_layout(plan, {}, {}), std::invalid_argument);
  const auto layout = order_layout(plan, {{0, 0}}, {});
  std::vector<double> w(layout.air_samples()), h(layout.air_samples());
  FlightTable short_table;
  short_table.resize(layout.states() - 1);
  EXPECT_THROW(order_flight(plan, {{0, 0}}, {}, w.data(), h.data(), short_table.out()), std::invalid_argument);
}
