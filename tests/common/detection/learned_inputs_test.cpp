#include "detection/learned_inputs.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace updraft;
using namespace updraft::detection;

namespace {

// The air's netto: 1 m/s until t = 20 s, then 3 m/s; turning at 0.2 rad/s from t = 24 s;
// climbing 2 m/s from t = 0; the airspeed 25 m/s, then 22 m/s from t = 36 s.
double netto_at(double t) { return t <= 20.0 ? 1.0 : 3.0; }
double turn_at(double t) { return t <= 24.0 ? 0.0 : -0.2; }  // left: |turn| is what counts

InputHistory observed_every(double interval_s, double until_s) {
  InputHistory h;
  for (double t = 0.0; t <= until_s + 1e-9; t += interval_s) {
    Motion m;
    m.t_s = t;
    m.dt_s = t > 0 ? interval_s : 0.0;
    m.netto_m_s = netto_at(t);
    m.turn_rate_rad_s = turn_at(t);
    h.add(m, t < 36.0 ? 25.0 : 22.0, 500.0 + 2.0 * t);
  }
  return h;
}

Eigen::VectorXd summary_of(const InputHistory& h) {
  Eigen::VectorXd s(kSummaryInputs);
  h.summary(s);
  return s;
}

double at(const Eigen::VectorXd& s, SummaryInput i) { return s(static_cast<Eigen::Index>(i)); }

}  // namespace

TEST(InputHistory, WindowsAreOfTimeSoEveryFixIntervalMeansTheSame) {
  // GIVEN the same flight logged every 1 s and every 4 s, both up to t = 40 s
  const auto fine = summary_of(observed_every(1.0, 40.0));
  const auto coarse = summary_of(observed_every(4.0, 40.0));
  // THEN the windowed means agree where the windows hold whole intervals of both
  for (auto i : {SummaryInput::kNetto4s, SummaryInput::kNetto8s, SummaryInput::kNetto16s, SummaryInput::kNetto32s,
                 SummaryInput::kNettoTrend, SummaryInput::kTurn8s, SummaryInput::kAltitudeClimb16s})
    EXPECT_NEAR(at(fine, i), at(coarse, i), 1e-12) << summary_input_name(static_cast<std::size_t>(i));
  // ... and are what the flight was: 3 m/s over the last 16 s, (12 x 1 + 20 x 3) / 32 over 32 s
  EXPECT_NEAR(at(fine, SummaryInput::kNetto16s), 3.0, 1e-12);
  EXPECT_NEAR(at(fine, SummaryInput::kNetto32s), (12.0 * 1.0 + 20.0 * 3.0) / 32.0, 1e-12);
  EXPECT_NEAR(at(fine, SummaryInput::kNettoTrend), 0.0, 1e-12);  // 3 in both of the last two 8 s
  EXPECT_NEAR(at(fine, SummaryInput::kTurn8s), 0.2, 1e-12);
  EXPECT_NEAR(at(fine, SummaryInput::kTurn30s), 16.0 / 30.0 * 0.2, 1e-12);
  EXPECT_NEAR(at(fine, SummaryInput::kAltitudeClimb16s), 2.0, 1e-12);
  EXPECT_NEAR(at(fine, SummaryInput::kAirspeedChange8s), -3.0, 1e-12);
  EXPECT_EQ(at(fine, SummaryInput::kFixInterval), 1.0);
  EXPECT_EQ(at(coarse, SummaryInput::kFixInterval), 4.0);
  EXPECT_EQ(at(fine, SummaryInput::kNettoSpread16s), 0.0);
}

TEST(InputHistory, TheTrendAndSpreadSeeAStepUp) {
  // GIVEN the flight up to t = 28 s: the step to 3 m/s 8 s ago
  const auto s = summary_of(observed_every(1.0, 28.0));
  // THEN the last 8 s are 3 m/s, the 8 before 1 m/s: a trend of +2 m/s
  EXPECT_NEAR(at(s, SummaryInput::kNettoTrend), 2.0, 1e-12);
  EXPECT_NEAR(at(s, SummaryInput::kNetto8s), 3.0, 1e-12);
  EXPECT_EQ(at(s, SummaryInput::kNettoNow), 3.0);
  EXPECT_GT(at(s, SummaryInput::kNettoSpread16s), 0.9);  // half at 1, half at 3: sd 1
  EXPECT_LT(at(s, SummaryInput::kNettoSpread16s), 1.01);
}

TEST(InputHistory, TheSeriesIsOnAOneSecondGridWhateverTheFixInterval) {
  // GIVEN the flight logged every 4 s up to t = 40 s
  const auto h = observed_every(4.0, 40.0);
  Eigen::VectorXd x(2 * 32);
  // WHEN the last 32 s are asked for at 1 s
  h.series(x, 32.0, 1.0);
  // THEN sample k is at t = 40 - (31 - k): the fix at or before it
  for (int k = 0; k < 32; ++k) {
    const double t = 40.0 - (31 - k);
    const double fix_t = std::floor(t / 4.0) * 4.0;
    EXPECT_EQ(x(k), netto_at(fix_t)) << "netto at " << t;
    EXPECT_EQ(x(32 + k), std::abs(turn_at(fix_t))) << "turn at " << t;
  }
  EXPECT_THROW(h.series(x, 16.0, 1.0), std::invalid_argument);  // 16 samples do not fill 64
}

TEST(InputHistory, OnlyThePastCountsAndAnEarlierTimeStartsAFreshFlight) {
  auto h = observed_every(1.0, 40.0);
  const auto before = summary_of(h);
  // The history holds no more than it needs.
  EXPECT_LE(h.span_s(), InputHistory::kHistory_s + 1.0);
  EXPECT_GE(h.span_s(), InputHistory::kHistory_s - 1.0);
  // An observation back in time is a new flight: nothing of the old one remains.
  Motion m;
  m.t_s = 5.0;
  m.netto_m_s = -1.0;
  h.add(m, 25.0, 800.0);
  const auto after = summary_of(h);
  EXPECT_NE(at(before, SummaryInput::kNetto32s), at(after, SummaryInput::kNetto32s));
  EXPECT_EQ(at(after, SummaryInput::kNetto32s), -1.0);
  EXPECT_EQ(h.span_s(), 0.0);
  InputHistory empty;
  Eigen::VectorXd s(kSummaryInputs);
  EXPECT_THROW(empty.summary(s), std::logic_error);
}
