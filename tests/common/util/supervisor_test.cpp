// The supervisor's restart policy: back-off that doubles, a bound per minute, no restart
// for bad input.
#include "util/supervisor.h"

#include <gtest/gtest.h>

using updraft::RestartBudget;
using updraft::RestartPolicy;
using namespace std::chrono_literals;

TEST(RestartBudget, BackOffDoublesUpToItsBoundThenTheBudgetIsSpent) {
  RestartBudget b(RestartPolicy{500ms, 2000ms, 4});
  const auto t0 = RestartBudget::Clock::time_point{};
  const auto d1 = b.on_exit(137, t0);
  ASSERT_TRUE(d1.restart);
  EXPECT_EQ(d1.at, t0 + 500ms);
  EXPECT_EQ(b.on_exit(1, t0 + 1s).at, t0 + 1s + 1000ms);
  EXPECT_EQ(b.on_exit(1, t0 + 2s).at, t0 + 2s + 2000ms);
  EXPECT_EQ(b.on_exit(1, t0 + 3s).at, t0 + 3s + 2000ms);  // capped
  const auto spent = b.on_exit(1, t0 + 4s);
  EXPECT_FALSE(spent.restart);
  EXPECT_NE(spent.why.find("4 restarts in the last minute"), std::string::npos) << spent.why;
  EXPECT_EQ(b.restarts(), 4u);
}

TEST(RestartBudget, RestartsOlderThanAMinuteNoLongerCount) {
  RestartBudget b(RestartPolicy{500ms, 8000ms, 2});
  const auto t0 = RestartBudget::Clock::time_point{};
  EXPECT_TRUE(b.on_exit(1, t0).restart);
  EXPECT_TRUE(b.on_exit(1, t0 + 10s).restart);
  EXPECT_FALSE(b.on_exit(1, t0 + 20s).restart);
  const auto later = b.on_exit(1, t0 + 61s);
  EXPECT_TRUE(later.restart);
  EXPECT_EQ(later.at, t0 + 61s + 1000ms) << "one restart (at 10 s) still in the window";
}

TEST(RestartBudget, BadInputIsNeverRestarted) {
  RestartBudget b;
  const auto d = b.on_exit(2, RestartBudget::Clock::time_point{});
  EXPECT_FALSE(d.restart);
  EXPECT_NE(d.why.find("bad input"), std::string::npos);
}
