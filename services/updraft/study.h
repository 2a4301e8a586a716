#pragma once
/// `updraft study FILE`: every variant of a study swept, each into its own output folder,
/// and one comparison report of the zones. In process (lock-step), or with --workers N as
/// distributed sweeps over DDS, one per variant through the farm (`updraft run`), each
/// resumable from its run log.

#include <optional>
#include <string>

namespace updraft::cli {

struct StudyOptions {
  std::string study;
  std::string out_dir;  ///< default out/<study name>
  bool plots = true;
  unsigned lanes = 8;
  unsigned workers = 0;  ///< 0: in process; N: through the farm with N workers
  std::optional<int> domain;
};

int run_study(const StudyOptions& options);

}  // namespace updraft::cli
