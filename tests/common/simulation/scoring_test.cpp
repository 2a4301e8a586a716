#include "simulation/scoring.h"

#include <gtest/gtest.h>

using namespace updraft::simulation;
using updraft::learning::Verdict;

TEST(Scoring, ScriptedFlightByHand) {
  // GIVEN a 30-minute flight sampled every 10 s: sink, a thermal core from 600 s to 700 s,
  // sink again, a second core from 1200 s to 1250 s that the detector never calls.
  std::vector<TruthSample> truth;
  for (int t = 0; t <= 1800; t += 10) {
    double w = -0.5;
    if (t >= 600 && t < 700) w = 2.0;
    if (t >= 1200 && t < 1250) w = 1.5;
    if (t >= 700 && t < 720) w = 0.3;  // the edge: rising, not core
    truth.push_back({static_cast<double>(t), w});
  }
  std::vector<DetectionSample> det;
  for (int t = 0; t <= 1800; t += 10) {
    Verdict v = Verdict::kSinking;
    if (t >= 630 && t < 720) v = Verdict::kRising;    // called 30 s after entry, held to the edge
    if (t == 300 || t == 310) v = Verdict::kRising;   // one false alarm (two samples, one episode)
    if (t == 1500) v = Verdict::kRising;              // a second false alarm
    if (t >= 1200 && t < 1250) v = Verdict::kUncertain;
    det.push_back({static_cast<double>(t), v});
  }
  // WHEN scored with the core at w >= 1 m/s
  const auto s = score_flight(truth, det, {1.0});
  // THEN two encounters, the first found after 30 s, the second missed; two false alarms
  // in half an hour = 4 per hour.
  ASSERT_EQ(s.encounters.size(), 2u);
  EXPECT_DOUBLE_EQ(s.encounters[0].enter_s, 600);
  EXPECT_DOUBLE_EQ(s.encounters[0].exit_s, 700);
  EXPECT_TRUE(s.encounters[0].detected);
  EXPECT_DOUBLE_EQ(s.encounters[0].delay_s, 30);
  EXPECT_DOUBLE_EQ(s.encounters[1].enter_s, 1200);
  EXPECT_FALSE(s.encounters[1].detected);
  EXPECT_EQ(s.missed, 1u);
  EXPECT_EQ(s.false_alarms, 2u);
  EXPECT_DOUBLE_EQ(s.flight_hours, 0.5);
  EXPECT_DOUBLE_EQ(s.false_alarms_per_hour, 4.0);
  EXPECT_DOUBLE_EQ(s.mean_delay_s, 30);
  EXPECT_DOUBLE_EQ(s.max_delay_s, 30);
}

TEST(Scoring, VerdictsFollowThePapersRule) {
  using updraft::learning::classify;
  EXPECT_EQ(classify(0.96, 0.05), Verdict::kRising);
  EXPECT_EQ(classify(0.94, 0.05), Verdict::kUncertain);
  EXPECT_EQ(classify(-0.95, 0.05), Verdict::kSinking);
  EXPECT_EQ(classify(0.0, 0.05), Verdict::kUncertain);
}

TEST(Scoring, EmptyFlight) {
  const auto s = score_flight({}, {});
  EXPECT_TRUE(s.encounters.empty());
  EXPECT_EQ(s.false_alarms_per_hour, 0.0);
}
