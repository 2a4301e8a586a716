#pragma once
/// `updraft study FILE`: every variant of a study swept in process (in lock-step), each
/// into its own output folder, and one comparison report of the zones.

#include <string>

namespace updraft::cli {

struct StudyOptions {
  std::string study;
  std::string out_dir;  ///< default out/<study name>
  bool plots = true;
  unsigned lanes = 8;
};

int run_study(const StudyOptions& options);

}  // namespace updraft::cli
