#pragma once
/// What a test waits on where no participant of its own reaches the sweep (its processes in
/// network namespaces, under DDS-Security): the farm's progress samples from the pipe it
/// writes them to, as `updraft run` reads them. Start the farm as
/// `Subprocess(argv + {"--progress-fd", "3"}, env, 3)`.

#include <chrono>
#include <functional>
#include <string>

#include <fmt/format.h>

#include "dds/progress_pipe.h"
#include "support/subprocess.h"

namespace updraft::test {

class FarmProgress {
 public:
  static constexpr int kFd = 3;
  explicit FarmProgress(Subprocess& farm) : farm_(farm) {}

  /// Until a progress sample satisfies `pred`, or the timeout (or the farm's end).
  bool wait(const std::function<bool(const sweep::SweepProgress&)>& pred, std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (have_ && pred(latest_)) return true;
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return false;
      std::string bytes;
      if (!farm_.wait_for_report(bytes, left)) return false;
      reader_.feed(bytes);
      if (auto p = reader_.take()) {
        latest_ = std::move(*p);
        have_ = true;
      }
      if (!reader_.failed().empty()) return false;
    }
  }
  /// The latest sample, for failure messages.
  std::string describe() const {
    if (!have_) return "no progress sample from the farm" + (reader_.failed().empty() ? "" : ": " + reader_.failed());
    return fmt::format("farm progress: {}/{} runs, {} workers, {} atmospheres, {} gliders alive, waiting for '{}'",
                       latest_.runs_done(), latest_.runs_total(), latest_.workers_alive(), latest_.atmospheres_alive(),
                       latest_.gliders_alive(), latest_.waiting_for());
  }

 private:
  Subprocess& farm_;
  dds::ProgressPipeReader reader_;
  sweep::SweepProgress latest_;
  bool have_ = false;
};

}  // namespace updraft::test
