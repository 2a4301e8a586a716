// `updraft live` end to end with real processes: gliders fly through the quick preset's
// known thermal, the detector (trained on the spot) calls it, the score says so.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/subprocess.h"

using namespace std::chrono_literals;
using updraft::test::run_command;
using updraft::test::TempDir;
namespace fs = std::filesystem;

TEST(Live, TwoGlidersFindTheKnownThermal) {
  TempDir tmp;
  const std::string out = tmp.path() + "/live";
  std::string err;
  ASSERT_EQ(run_command({UPDRAFT_BIN_DIR "/updraft", "live", UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto",
                         "--gliders", "2", "--out", out, "--domain", "178", "--ros-naming"},
                        nullptr, &err, 300s),
            0)
      << err;
  std::ifstream in(out + "/score.json");
  const auto score = nlohmann::json::parse(in);
  ASSERT_TRUE(score["aircraft"].contains("g1")) << score.dump();
  ASSERT_TRUE(score["aircraft"].contains("g2")) << score.dump();
  for (const char* id : {"g1", "g2"}) {
    const auto& a = score["aircraft"][id];
    // 200 s at 0.1 s: 2000 steps, a detection for each full 8-sample window.
    EXPECT_EQ(a["steps"], 2000) << id;
    EXPECT_EQ(a["detections"], 2000 - 8 + 1) << id;
    ASSERT_EQ(a["encounters"].size(), 1u) << id;
    EXPECT_TRUE(a["encounters"][0]["detected"]) << id;
    EXPECT_EQ(a["missed_thermals"], 0) << id;
    EXPECT_EQ(a["false_alarms"], 0) << id;
  }
  EXPECT_TRUE(fs::is_regular_file(out + "/flight_g1.csv"));
  EXPECT_TRUE(fs::is_regular_file(out + "/flight_g1.png"));
  EXPECT_FALSE(fs::exists(out + ".logs"));
  EXPECT_THAT(err, ::testing::HasSubstr("training one first"));
}
