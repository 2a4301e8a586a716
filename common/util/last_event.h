#pragma once
/// When something last happened, marked by one thread (a DDS listener, say) and read by
/// another (a loop that waits for a stream to go quiet before it stops). Lock-free: the
/// listener never waits on the reader.

#include <atomic>
#include <chrono>
#include <algorithm>
#include <thread>

namespace updraft {

class LastEvent {
 public:
  using Clock = std::chrono::steady_clock;

  /// As though something happened at `start`.
  explicit LastEvent(Clock::time_point start = Clock::now()) : ticks_(start.time_since_epoch().count()) {}

  void mark(Clock::time_point at = Clock::now()) { ticks_.store(at.time_since_epoch().count(), std::memory_order_release); }
  Clock::time_point last() const { return Clock::time_point(Clock::duration(ticks_.load(std::memory_order_acquire))); }

  /// Waits until nothing was marked for `quiet`, polling every `poll`, for at most `bound`.
  /// True once it was quiet; false if events still came at the bound.
  bool wait_quiet(Clock::duration quiet, Clock::duration bound,
                  Clock::duration poll = std::chrono::milliseconds(100)) const {
    const auto until = Clock::now() + bound;
    for (;;) {
      const auto now = Clock::now();
      if (now - last() >= quiet) return true;
      if (now >= until) return false;
      std::this_thread::sleep_for(std::min(poll, until - now));
    }
  }

 private:
  std::atomic<Clock::rep> ticks_;
};

}  // namespace updraft
