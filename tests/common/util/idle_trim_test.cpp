// When a stage gives its free heap back (util/idle_trim.h).
#include "util/idle_trim.h"

#include <gtest/gtest.h>

using updraft::util::IdleTrim;
using namespace std::chrono_literals;

namespace {
const IdleTrim::Clock::time_point t0 = IdleTrim::Clock::time_point{} + 1h;
}

TEST(IdleTrim, NothingBeforeAnyWork) {
  IdleTrim trim(2s);
  EXPECT_FALSE(trim.due(t0, false, false));
  EXPECT_FALSE(trim.due(t0 + 1h, false, false));
}

TEST(IdleTrim, OnceTheBoundAfterWorkThenNotAgainUntilMoreWork) {
  IdleTrim trim(2s);
  EXPECT_FALSE(trim.due(t0, true, false));
  EXPECT_FALSE(trim.due(t0 + 1999ms, false, false));
  EXPECT_TRUE(trim.due(t0 + 2s, false, false));
  EXPECT_FALSE(trim.due(t0 + 10s, false, false)) << "once a stretch of idleness";
  EXPECT_FALSE(trim.due(t0 + 11s, true, false));
  EXPECT_FALSE(trim.due(t0 + 12s, false, false));
  EXPECT_TRUE(trim.due(t0 + 13s, false, false)) << "re-armed by the work";
}

TEST(IdleTrim, NotWhileWorkWaitsForMoreInput) {
  IdleTrim trim(2s);
  trim.due(t0, true, false);
  EXPECT_FALSE(trim.due(t0 + 5s, false, true)) << "mid-sweep: an order waits for its control set";
  EXPECT_TRUE(trim.due(t0 + 6s, false, false));
}
