#pragma once
/// `updraft simulate SCENARIO --igc DIR`: simulated flights of several glider types through a
/// scenario's thermal field, written as IGC logs at the fix intervals and with or without the
/// TAS/VAT extensions asked for, each with its truth file beside it.

#include <string>
#include <vector>

namespace updraft::cli {

struct SimulateOptions {
  std::string scenario;
  std::string igc_dir;
  unsigned gliders = 4;
  std::vector<std::string> types;                ///< default: every sailplane type
  std::vector<unsigned> intervals_s{1, 2, 4, 8};
  std::string tas = "both";                      ///< with, without, both
};

int run_simulate(const SimulateOptions& options);

}  // namespace updraft::cli
