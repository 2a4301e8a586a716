// Bounded per-id state.
#include "util/recent_map.h"

#include <gtest/gtest.h>

using updraft::RecentMap;
using namespace std::chrono_literals;
using Time = RecentMap<int>::Clock::time_point;

TEST(RecentMap, AWriterInventingAnIdPerSampleCannotGrowItPastItsCapacity) {
  RecentMap<int> m(100, 60s);
  const Time t0{};
  m.use("g1", t0) = 7;
  for (int i = 0; i < 10'000; ++i) {
    m.use("stranger-" + std::to_string(i), t0 + 1ms * i);
    m.use("g1", t0 + 1ms * i);  // the real aircraft keeps flying
  }
  EXPECT_EQ(m.size(), 100u);
  EXPECT_EQ(m.evicted(), 10'000u - 99u);
  bool made = true;
  EXPECT_EQ(m.use("g1", t0 + 10s, &made), 7) << "the aircraft in use is kept";
  EXPECT_FALSE(made);
}

TEST(RecentMap, WhatIsNotHeardOfForAWhileIsForgotten) {
  RecentMap<int> m(100, 60s);
  const Time t0{};
  m.use("a", t0) = 1;
  m.use("b", t0 + 30s) = 2;
  EXPECT_EQ(m.forget_idle(t0 + 61s), 1u);
  EXPECT_FALSE(m.contains("a"));
  EXPECT_TRUE(m.contains("b"));
  bool made = false;
  EXPECT_EQ(m.use("a", t0 + 62s, &made), 0) << "a new flight";
  EXPECT_TRUE(made);
}
