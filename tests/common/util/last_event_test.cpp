// LastEvent: marked by one thread, read by another. Under ThreadSanitizer (scripts/tsan)
// the threads below are a data race unless the time is an atomic: the race live's
// detection reader had, which no other test could see.
#include "util/last_event.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

using namespace std::chrono_literals;
using updraft::LastEvent;

TEST(LastEvent, AMarkFromAnotherThreadIsSeenAndTimeNeverGoesBack) {
  const auto start = LastEvent::Clock::now() - 1h;
  LastEvent last(start);
  EXPECT_EQ(last.last(), start);
  std::atomic<bool> marking{true};
  std::thread marker([&] {
    for (int i = 0; i < 2000; ++i) last.mark();
    marking = false;
  });
  // Read while the other thread writes: every value read is a mark's or the start's, in order.
  auto seen = last.last();
  while (marking) {
    const auto now = last.last();
    ASSERT_GE(now, seen);
    ASSERT_LE(now, LastEvent::Clock::now());
    seen = now;
  }
  marker.join();
  EXPECT_GT(last.last(), start + 59min);
}

TEST(LastEvent, WaitingForQuietEndsOnceTheMarksStopAndNotWhileTheyGoOn) {
  LastEvent last(LastEvent::Clock::now() - 1h);
  // Quiet from the start: at once.
  const auto t0 = LastEvent::Clock::now();
  EXPECT_TRUE(last.wait_quiet(1s, 10s));
  EXPECT_LT(LastEvent::Clock::now() - t0, 1s);
  // Marked every 5 ms from another thread: never a second of quiet within the 1.5-s bound
  // (the marker would have to be held off the CPU for a whole second).
  std::atomic<bool> go_on{true};
  const auto t1 = LastEvent::Clock::now();
  std::thread marker([&] {
    while (go_on) {
      last.mark();
      std::this_thread::sleep_for(5ms);
    }
  });
  while (last.last() < t1) std::this_thread::yield();  // the first mark
  EXPECT_FALSE(last.wait_quiet(1s, 1500ms, 10ms));
  EXPECT_GE(LastEvent::Clock::now() - t1, 1500ms);
  go_on = false;
  marker.join();
  // Once they stop, it is quiet one quiet period after the last mark.
  const auto stopped = last.last();
  EXPECT_TRUE(last.wait_quiet(200ms, 10s, 10ms));
  EXPECT_GE(LastEvent::Clock::now() - stopped, 200ms);
}
