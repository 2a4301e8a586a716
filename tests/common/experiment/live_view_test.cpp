#include "experiment/live_view.h"

#include <gtest/gtest.h>

namespace updraft::experiment {
namespace {

TEST(LiveView, KeepsEachAircraftsLatestPositionVerdictAndTruth) {
  LiveView view;
  view.on_state("g2", 100000, 1.0, 2.0, 500.0);
  view.on_state("g1", 100000, 3.0, 4.0, 600.0);
  view.on_air("g1", 100000, 1.5);
  view.on_detection("g1", 100000, 2, 0.75);
  view.on_state("g1", 200000, 5.0, 6.0, 599.0);
  const auto s = view.snapshot();
  ASSERT_EQ(s["aircraft"].size(), 2u);
  const auto& g1 = s["aircraft"][0];  // by id
  EXPECT_EQ(g1["id"], "g1");
  EXPECT_DOUBLE_EQ(g1["t_s"].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(g1["x_m"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(g1["z_m"].get<double>(), 599.0);
  EXPECT_EQ(g1["verdict"], 2);
  EXPECT_DOUBLE_EQ(g1["output"].get<double>(), 0.75);
  EXPECT_DOUBLE_EQ(g1["true_w_m_s"].get<double>(), 1.5);
  const auto& g2 = s["aircraft"][1];
  EXPECT_TRUE(g2["verdict"].is_null());
  EXPECT_TRUE(g2["true_w_m_s"].is_null());
  EXPECT_EQ(s["counts"]["states"], 3);
  EXPECT_EQ(s["counts"]["detections"], 1);
}

TEST(LiveView, ColoursATrackPointByTheVerdictOfItsState) {
  LiveView view;
  view.on_state("g1", 100000, 0.0, 0.0, 500.0);
  view.on_detection("g1", 100000, 0, -0.5);
  view.on_state("g1", 200000, 10.0, 0.0, 500.0);  // no verdict for it yet: the last one's
  view.on_detection("g1", 200000, 2, 0.9);
  const auto track = view.snapshot()["tracks"]["g1"];
  ASSERT_EQ(track.size(), 2u);
  EXPECT_EQ(track[0][2], 0);
  EXPECT_EQ(track[1][2], 2);
  const auto series = view.snapshot()["series"]["g1"];
  ASSERT_EQ(series.size(), 2u);
  EXPECT_DOUBLE_EQ(series[1][0].get<double>(), 0.2);
  EXPECT_DOUBLE_EQ(series[1][1].get<double>(), 0.9);
}

TEST(LiveView, DetailsOnlyTheFirstAircraftAndBoundsTheirHistory) {
  LiveView::Options options;
  options.detailed_aircraft = 2;
  options.track_points = 3;
  options.series_points = 2;
  LiveView view(options);
  for (int k = 0; k < 10; ++k) {
    for (const char* id : {"a", "b", "c"}) {
      view.on_state(id, 100000u * k, k, 0.0, 500.0);
      view.on_detection(id, 100000u * k, 1, 0.0);
    }
  }
  const auto s = view.snapshot();
  EXPECT_EQ(s["aircraft"].size(), 3u);  // every aircraft's latest state
  EXPECT_EQ(s["tracks"].size(), 2u);    // but tracks of the first two only
  EXPECT_FALSE(s["tracks"].contains("c"));
  ASSERT_EQ(s["tracks"]["a"].size(), 3u);
  EXPECT_DOUBLE_EQ(s["tracks"]["a"][0][0].get<double>(), 7.0);  // the oldest kept
  EXPECT_EQ(s["series"]["b"].size(), 2u);
}

TEST(LiveView, ShowsThermalsProgressAndServices) {
  LiveView view;
  EXPECT_TRUE(view.snapshot()["sweep"].is_null());
  const auto v0 = view.version();
  view.on_thermals(3000000, {{800.0, 0.0, 150.0, 3.0}});
  view.on_progress({"s-1", 120, 500, 4, 55.5, false, ""});
  view.on_service("worker", "w1", "i-1", true);
  view.on_service("", "", "i-1", false);  // a liveliness loss names only the instance
  EXPECT_GT(view.version(), v0);
  const auto s = view.snapshot();
  EXPECT_DOUBLE_EQ(s["thermals"]["t_s"].get<double>(), 3.0);
  ASSERT_EQ(s["thermals"]["list"].size(), 1u);
  EXPECT_DOUBLE_EQ(s["thermals"]["list"][0]["radius_m"].get<double>(), 150.0);
  EXPECT_EQ(s["sweep"]["runs_done"], 120);
  EXPECT_EQ(s["sweep"]["runs_total"], 500);
  ASSERT_EQ(s["services"].size(), 1u);
  EXPECT_EQ(s["services"][0]["role"], "worker");
  EXPECT_EQ(s["services"][0]["name"], "w1");
  EXPECT_EQ(s["services"][0]["alive"], false);
}

}  // namespace
}  // namespace updraft::experiment
