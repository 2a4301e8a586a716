// The process skeleton's signal bridge.
#include "dds/service.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstdlib>

namespace {

bool blocked(int sig) {
  sigset_t now;
  pthread_sigmask(SIG_SETMASK, nullptr, &now);
  return sigismember(&now, sig) == 1;
}

}  // namespace

TEST(StopSignal, GivesTheSignalMaskBackWhenDestroyed) {
  // GIVEN a thread that takes SIGINT and SIGTERM
  ASSERT_FALSE(blocked(SIGINT));
  ASSERT_FALSE(blocked(SIGTERM));
  {
    // WHEN a stop signal bridge lives and goes (a farm sweep inside `updraft study`)
    updraft::dds::StopSignal stop;
    EXPECT_TRUE(blocked(SIGINT));
    EXPECT_TRUE(blocked(SIGTERM));
  }
  // THEN Ctrl-C reaches the thread again
  EXPECT_FALSE(blocked(SIGINT));
  EXPECT_FALSE(blocked(SIGTERM));
}

TEST(StopSignal, KeepsWhatWasBlockedBefore) {
  sigset_t usr1;
  sigemptyset(&usr1);
  sigaddset(&usr1, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &usr1, nullptr);
  { updraft::dds::StopSignal stop; }
  EXPECT_TRUE(blocked(SIGUSR1));
  EXPECT_FALSE(blocked(SIGINT));
  pthread_sigmask(SIG_UNBLOCK, &usr1, nullptr);
}

TEST(StopSignal, ASignalRequestsTheStop) {
  updraft::dds::StopSignal stop;
  ASSERT_FALSE(stop.stop_requested());
  kill(getpid(), SIGTERM);  // blocked in every thread but the bridge's, which takes it
  bool stopped = false;
  for (int i = 0; i < 50 && !stopped; ++i) stopped = stop.wait_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(stopped);
}

TEST(RenewalPolicy, TheEnvironmentSetsItsBoundsAndABadOneIsOneLineNamingTheVariable) {
  // GIVEN no setting: the defaults (a lease's 10 s for a freeze, 1.5 s for a handshake)
  ::unsetenv("UPDRAFT_FROZEN_BOUND_S");
  ::unsetenv("UPDRAFT_HANDSHAKE_TIMEOUT_S");
  EXPECT_EQ(updraft::dds::RenewalPolicy::from_environment().frozen_bound, std::chrono::milliseconds(10000));
  // WHEN each is set THEN each is taken, in seconds
  ::setenv("UPDRAFT_FROZEN_BOUND_S", "600", 1);
  ::setenv("UPDRAFT_HANDSHAKE_TIMEOUT_S", "2.5", 1);
  const auto p = updraft::dds::RenewalPolicy::from_environment();
  EXPECT_EQ(p.frozen_bound, std::chrono::milliseconds(600000));
  EXPECT_EQ(p.handshake_bound, std::chrono::milliseconds(2500));
  // ... and one out of range is refused, naming it and what it allows
  ::setenv("UPDRAFT_FROZEN_BOUND_S", "-1", 1);
  try {
    (void)updraft::dds::RenewalPolicy::from_environment();
    ADD_FAILURE() << "accepted -1";
  } catch (const std::exception& e) {
    EXPECT_STREQ(e.what(), "UPDRAFT_FROZEN_BOUND_S='-1': allowed (0, 3600] seconds");
  }
  ::unsetenv("UPDRAFT_FROZEN_BOUND_S");
  ::unsetenv("UPDRAFT_HANDSHAKE_TIMEOUT_S");
}
