// The supervisor's restart policy: back-off that doubles, a bound per minute, no restart
// for bad input.
#include "util/supervisor.h"

#include <gtest/gtest.h>

using updraft::RestartBudget;
using updraft::RestartPolicy;
using updraft::UnseenChildWatch;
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

TEST(UnseenChildWatch, AChildRunningThroughAWaitForItsRoleIsRestartedOncePastTheGrace) {
  using C = UnseenChildWatch::Clock;
  const C::time_point t0{};
  UnseenChildWatch w(20s);
  const std::optional<C::time_point> started = t0;
  EXPECT_FALSE(w.restart_now("", started, t0));
  EXPECT_FALSE(w.restart_now("glider", started, t0 + 1s));   // the wait begins
  EXPECT_FALSE(w.restart_now("glider", started, t0 + 20s));  // 19 s: within the grace
  EXPECT_TRUE(w.restart_now("glider", started, t0 + 22s));
  EXPECT_FALSE(w.restart_now("glider", started, t0 + 40s)) << "once per episode";
  // A new episode (the glider was seen, then is missing again) may fire again.
  EXPECT_FALSE(w.restart_now("", started, t0 + 41s));
  EXPECT_FALSE(w.restart_now("glider", started, t0 + 42s));
  EXPECT_TRUE(w.restart_now("glider", started, t0 + 63s));
}

TEST(UnseenChildWatch, NoChildOfTheRoleOrOneStartedDuringTheWaitIsLeftAlone) {
  using C = UnseenChildWatch::Clock;
  const C::time_point t0{};
  UnseenChildWatch w(20s);
  EXPECT_FALSE(w.restart_now("worker", std::nullopt, t0));
  EXPECT_FALSE(w.restart_now("worker", std::nullopt, t0 + 30s)) << "none runs: nothing to restart (the supervisor starts it)";
  // Started 5 s into the wait (a restart already under way): its own handshakes may still come.
  EXPECT_FALSE(w.restart_now("worker", t0 + 5s, t0 + 40s));
}
