#pragma once
/// What a test waits on where its own participant cannot go (a process inside a network
/// namespace, a secure domain): the samples that `updraft echo TOPIC` prints, one JSON object
/// per line on its stdout. These are DDS samples as they arrived, not a service's log text.
/// (support/sweep_watch.h reads them directly where the test shares the sweep's network.)

#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "support/subprocess.h"

namespace updraft::test {

class EchoWatch {
 public:
  /// `argv`: the whole command, `updraft echo TOPIC --domain D …`, or that wrapped to run
  /// inside a namespace (NetnsCluster::in).
  explicit EchoWatch(std::vector<std::string> argv, std::map<std::string, std::string> env = {})
      : process_(std::move(argv), std::move(env)) {}
  ~EchoWatch() {
    if (process_.running()) process_.signal(SIGTERM);
    if (process_.wait(std::chrono::seconds(20)) < 0) process_.signal(SIGKILL);
  }
  EchoWatch(const EchoWatch&) = delete;
  EchoWatch& operator=(const EchoWatch&) = delete;

  /// Until a sample satisfies `pred`, or the timeout. Each sample is offered once, in the
  /// order it arrived; a later wait goes on from the one after the sample that satisfied.
  bool wait(const std::function<bool(const nlohmann::json&)>& pred, std::chrono::milliseconds timeout) {
    return process_.wait_for_stdout(
        [&](const std::string& out) {
          for (auto nl = out.find('\n', offset_); nl != std::string::npos; nl = out.find('\n', offset_)) {
            auto sample = nlohmann::json::parse(out.begin() + static_cast<std::ptrdiff_t>(offset_),
                                                out.begin() + static_cast<std::ptrdiff_t>(nl), nullptr, false);
            offset_ = nl + 1;
            if (sample.is_discarded() || !sample.is_object()) continue;
            latest_ = std::move(sample);
            if (pred(latest_)) return true;
          }
          return false;
        },
        timeout);
  }

  /// The last sample offered (null before the first).
  const nlohmann::json& latest() const { return latest_; }

  /// For failure messages: the last sample and what echo logged.
  std::string describe() { return "last sample: " + latest_.dump() + "\necho's log:\n" + process_.stderr_text(); }

 private:
  Subprocess process_;
  std::size_t offset_ = 0;
  nlohmann::json latest_;
};

}  // namespace updraft::test
