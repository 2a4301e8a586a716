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

namespace {

using updraft::Supervisor;
using updraft::SupervisorOptions;
using Kind = Supervisor::Action::Kind;
using Time = Supervisor::Clock::time_point;

/// GIVEN a farm, a glider and two workers under supervision
Supervisor sweep_supervisor(SupervisorOptions o = {}) {
  return Supervisor({{"farm", "farm", true}, {"glider-1", "glider", false}, {"w1", "worker", false}, {"w2", "worker", false}}, o);
}

std::string summary(const std::vector<Supervisor::Action>& actions) {
  std::string s;
  for (const auto& a : actions) {
    if (!s.empty()) s += "; ";
    switch (a.kind) {
      case Kind::kStart: s += "start " + a.child; break;
      case Kind::kSignal: s += (a.signal == SIGKILL ? "kill " : "term ") + a.child; break;
      case Kind::kFinish: s += "finish " + std::to_string(a.exit_code); break;
      case Kind::kLog: s += "log"; break;
    }
  }
  return s;
}

}  // namespace

TEST(Supervisor, AFailedChildIsRestartedAfterItsBackOff) {
  auto s = sweep_supervisor();
  const Time t0{};
  EXPECT_EQ(summary(s.start(t0)), "start farm; start glider-1; start w1; start w2");
  const auto exit = s.exited("w1", 137, t0 + 1s);  // SIGKILLed from outside
  ASSERT_EQ(summary(exit), "log");
  EXPECT_EQ(exit[0].why, "w1 exited with signal 9 (Killed); restarting in 0.5 s (restart 1 in the last minute, at most 5)");
  EXPECT_EQ(summary(s.tick(t0 + 1s + 400ms)), "") << "within the 0.5 s back-off";
  const auto again = s.tick(t0 + 1s + 500ms);
  ASSERT_EQ(summary(again), "start w1");
  EXPECT_EQ(again[0].restart, 1u);
  EXPECT_EQ(s.restarts(), 1u);
}

TEST(Supervisor, ACleanExitIsNotRestartedUntilTheFarmNeedsTheRole) {
  // Restart=on-failure: exit 0 means someone stopped it.
  auto s = sweep_supervisor();
  const Time t0{};
  s.start(t0);
  EXPECT_EQ(summary(s.exited("glider-1", 0, t0 + 1s)), "log");
  EXPECT_EQ(summary(s.tick(t0 + 30s)), "");
  EXPECT_FALSE(s.running("glider-1"));
  // WHEN the farm says it needs a glider, and none runs
  EXPECT_EQ(summary(s.need("glider", t0 + 31s)), "start glider-1");
  EXPECT_TRUE(s.running("glider-1"));
}

TEST(Supervisor, BadInputEndsTheRunAndStopsTheOthers) {
  auto s = sweep_supervisor();
  const Time t0{};
  s.start(t0);
  EXPECT_EQ(summary(s.exited("w2", 2, t0)), "term farm; term glider-1; term w1");
  for (const char* c : {"farm", "glider-1"}) EXPECT_EQ(summary(s.exited(c, 0, t0 + 1s)), "");
  const auto last = s.exited("w1", 0, t0 + 1s);
  ASSERT_EQ(summary(last), "finish 2");
  EXPECT_EQ(last[0].why, "w2 exited with code 2 and is not restarted: exit code 2 means bad input: a restart cannot help");
}

TEST(Supervisor, TheFarmDoneEndsTheRunAndWhatDoesNotStopIsKilled) {
  auto s = sweep_supervisor();
  const Time t0{};
  s.start(t0);
  EXPECT_EQ(summary(s.exited("farm", 0, t0 + 5s)), "term glider-1; term w1; term w2");
  s.exited("glider-1", 0, t0 + 5s);
  s.exited("w1", 0, t0 + 5s);
  EXPECT_EQ(summary(s.tick(t0 + 14s)), "") << "w2 has 10 s to stop";
  EXPECT_EQ(summary(s.tick(t0 + 15s)), "kill w2");
  EXPECT_EQ(summary(s.tick(t0 + 16s)), "") << "one SIGKILL";
  EXPECT_EQ(summary(s.exited("w2", 137, t0 + 16s)), "finish 0");
  EXPECT_TRUE(s.finished());
}

TEST(Supervisor, AWedgedChildTheFarmCannotSeeGetsSigtermThenSigkillThenARestart) {
  SupervisorOptions o;
  o.unseen_grace = 20s;
  o.kill_grace = 5s;
  auto s = sweep_supervisor(o);
  const Time t0{};
  s.start(t0);
  EXPECT_EQ(summary(s.need("glider", t0 + 2s)), "");
  EXPECT_EQ(summary(s.need("glider", t0 + 21s)), "") << "19 s of waiting: within the grace";
  EXPECT_EQ(summary(s.need("glider", t0 + 23s)), "term glider-1");
  EXPECT_EQ(summary(s.need("glider", t0 + 24s)), "") << "once per episode";
  // It ignores the SIGTERM (wedged): killed after the kill grace
  EXPECT_EQ(summary(s.tick(t0 + 27s)), "");
  EXPECT_EQ(summary(s.tick(t0 + 28s)), "kill glider-1");
  EXPECT_EQ(summary(s.tick(t0 + 29s)), "");
  // Once it has exited (by the signal, or cleanly) it is started again, after its back-off
  EXPECT_EQ(summary(s.exited("glider-1", 137, t0 + 28s)), "log");
  EXPECT_EQ(summary(s.tick(t0 + 28s + 500ms)), "start glider-1");
}

TEST(Supervisor, AChildStoppedToBeRestartedThatExitsCleanlyIsRestarted) {
  auto s = sweep_supervisor();
  const Time t0{};
  s.start(t0);
  s.need("worker", t0 + 1s);
  EXPECT_EQ(summary(s.need("worker", t0 + 22s)), "term w1; term w2");
  s.exited("w1", 0, t0 + 22s);  // its own SIGTERM handling: exit 0
  EXPECT_EQ(summary(s.tick(t0 + 23s)), "start w1");
}

TEST(Supervisor, RestartsRunOutAndTheRunFinishesWithTheChildsCode) {
  SupervisorOptions o;
  o.restarts.max_restarts_per_minute = 2;
  auto s = sweep_supervisor(o);
  Time t{};
  s.start(t);
  for (int i = 0; i < 2; ++i) {
    s.exited("w1", 1, t);
    t += 10s;
    EXPECT_EQ(summary(s.tick(t)), "start w1");
  }
  EXPECT_EQ(summary(s.exited("w1", 1, t)), "term farm; term glider-1; term w2");
  EXPECT_EQ(summary(s.tick(t + 1s)), "") << "no restart once it is over";
  for (const char* c : {"farm", "glider-1"}) s.exited(c, 0, t);
  const auto last = s.exited("w2", 0, t);
  ASSERT_EQ(summary(last), "finish 1");
  EXPECT_EQ(last[0].why, "w1 exited with code 1 and is not restarted: 2 restarts in the last minute, the most allowed");
}

TEST(Supervisor, CtrlCStopsEverythingAndFinishesWith130) {
  auto s = sweep_supervisor();
  const Time t0{};
  s.start(t0);
  EXPECT_EQ(summary(s.exited("w1", 137, t0)), "log");
  EXPECT_EQ(summary(s.stop(130, "interrupted", t0 + 1s)), "term farm; term glider-1; term w2");
  EXPECT_EQ(summary(s.tick(t0 + 2s)), "") << "no restart of w1 while stopping";
  for (const char* c : {"farm", "glider-1"}) s.exited(c, 130, t0 + 2s);
  EXPECT_EQ(summary(s.exited("w2", 130, t0 + 2s)), "finish 130");
}
