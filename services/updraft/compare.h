#pragma once
/// `updraft compare [EXPERIMENT]`: every detector on the same simulated flights of the
/// experiment's live block (noise, gusts, closed loop), one table and plots.

#include <string>

namespace updraft::cli {

struct CompareCliOptions {
  std::string experiment;
  std::string model;  ///< neuron; empty = train one on the experiment itself first
  std::string out_dir;
  unsigned gliders = 4;
  bool plots = true;
};

int run_compare(const CompareCliOptions& options);

}  // namespace updraft::cli
