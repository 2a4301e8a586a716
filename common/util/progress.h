#pragma once
/// A one-line progress bar on a terminal (stderr), or a log line every 10 % elsewhere.

#include <chrono>
#include <cstdio>
#include <string>

namespace updraft {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  /// `extra` is appended after the rate and ETA (e.g. "workers 2").
  void update(std::size_t done, std::size_t total, const std::string& extra = "");
  void finish();
  /// Ends the bar's line on a terminal, so that a log line can follow; the next update redraws.
  void interrupt();

 private:
  std::string label_;
  bool tty_ = false;
  int last_decile_ = -1;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace updraft
