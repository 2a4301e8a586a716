#pragma once
/// What the sweep integration tests read from logs and output folders, in one place.

#include <fstream>
#include <regex>
#include <string>

#include "support/subprocess.h"

namespace updraft::test {

/// Largest "N/" after `prefix` in a log: the farm's "progress: N/M" or updraft run's "sweep X: N/M".
inline int progress_of(const std::string& log, const std::string& prefix = "progress: ") {
  const std::regex re(prefix + "(\\d+)/");
  int best = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), re); it != std::sregex_iterator(); ++it) {
    best = std::max(best, std::stoi((*it)[1]));
  }
  return best;
}

/// The farm's closing count in its log: all `runs` in, any duplicates matched byte for byte,
/// and none that failed its integrity checks.
inline bool all_runs_in_intact(const std::string& log, int runs) {
  return std::regex_search(log, std::regex("all " + std::to_string(runs) +
                                           " runs in; [0-9]+ duplicate results matched byte for byte, 0 integrity errors"));
}

/// The instance (GUID prefix) a service logged at start.
inline std::string instance_in(const std::string& log) {
  std::smatch m;
  return std::regex_search(log, m, std::regex("instance ([0-9a-f]{24}), experiment")) ? m[1].str() : "";
}

/// Worker processes whose results counted, from a sweep's report.md.
inline int contributors(const std::string& out_dir) {
  std::smatch m;
  const std::string report = read_file(out_dir + "/report.md");
  return std::regex_search(report, m, std::regex("over DDS by (\\d+) worker process")) ? std::stoi(m[1]) : -1;
}

/// The quick preset with `runs` runs per alpha and the paper's 100 epochs, named "medium",
/// written into `dir`; returns its path.
inline std::string write_medium_experiment(const std::string& dir, int runs) {
  const std::string source = UPDRAFT_SOURCE_DIR;
  std::string text = read_file(source + "/deploy/experiments/quick.textproto");
  text.replace(text.find("../aircraft/"), 12, source + "/deploy/aircraft/");
  text.replace(text.find("runs: 8"), 7, "runs: " + std::to_string(runs));
  text.replace(text.find("epochs: 20"), 10, "epochs: 100");
  text.replace(text.find("name: \"quick\""), 13, "name: \"medium\"");
  const std::string path = dir + "/medium.textproto";
  std::ofstream(path) << text;
  return path;
}

}  // namespace updraft::test
