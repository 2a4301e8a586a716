#pragma once
/// A step that must not hang: `WedgeGuard guard(bound, on_wedged)` before it, `guard.disarm()`
/// after. Should the step still run `bound` later, `on_wedged` runs on the guard's thread
/// (the step's own thread is stuck, so it cannot be told). `restart_self` is what a service
/// does then: the same program again, in this process.

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace updraft::util {

class WedgeGuard {
 public:
  WedgeGuard(std::chrono::milliseconds bound, std::function<void()> on_wedged);
  ~WedgeGuard();  ///< disarms
  WedgeGuard(const WedgeGuard&) = delete;
  WedgeGuard& operator=(const WedgeGuard&) = delete;
  void disarm();

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool disarmed_ = false;
  std::thread thread_;
};

/// Replaces this process's image with its own program, its arguments (/proc/self/cmdline)
/// and environment: same pid, every thread and Fast DDS's state gone. Descriptors above 2 are
/// closed on the way (sockets of a wedged participant), but for those in `keep` (ones its
/// command line names). Returns only if exec failed.
void restart_self(const std::vector<int>& keep = {});

}  // namespace updraft::util
