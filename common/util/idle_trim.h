#pragma once
/// When a long-lived loop gives its heap's free pages back to the system: once after each
/// stretch of work, when it has been idle `bound` with nothing held waiting for more input.
/// Services keep freed pages otherwise (run_service's M_TRIM_THRESHOLD), so that a sweep's
/// batches reuse them; a stage that lives through many sweeps then holds its busiest one's
/// peak for good. Pure: the caller trims (malloc_trim) when `due` says so.

#include <chrono>

namespace updraft::util {

class IdleTrim {
 public:
  using Clock = std::chrono::steady_clock;
  explicit IdleTrim(Clock::duration bound) : bound_(bound) {}

  /// After each turn of the loop: `worked`, it did some work in this turn; `waiting`, it holds
  /// work that waits for more input (an order for its control set: mid-sweep). True once per
  /// stretch of work, the first turn `bound` after its last work with nothing waiting.
  bool due(Clock::time_point now, bool worked, bool waiting) {
    if (worked) {
      last_work_ = now;
      armed_ = true;
      return false;
    }
    if (!armed_ || waiting || now - last_work_ < bound_) return false;
    armed_ = false;
    return true;
  }

 private:
  Clock::duration bound_;
  Clock::time_point last_work_{};
  bool armed_ = false;  ///< work since the last trim (none before the first)
};

}  // namespace updraft::util
