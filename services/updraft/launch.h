#pragma once
/// `updraft run`: the whole distributed sweep on this machine, as child processes talking
/// over DDS; progress read from the farm's topic; everything stopped at the end or on Ctrl-C.

#include <optional>
#include <string>

namespace updraft::cli {

struct RunOptions {
  std::string experiment;
  std::string out_dir;
  unsigned workers = 2;
  std::optional<int> domain;
  std::string qos;
  bool plots = true;
};

/// Returns the process exit code: 0 done, 130 interrupted, else the failing child's code.
int run_distributed(const RunOptions& options);

}  // namespace updraft::cli
