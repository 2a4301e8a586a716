#pragma once
/// `updraft compare [SCENARIO ...]`: every detector on the same simulated flights of each
/// scenario's live block (noise, gusts, closed loop), one table per scenario, every score
/// with its 95 % interval over the gliders.

#include <string>
#include <vector>

namespace updraft::cli {

struct CompareCliOptions {
  std::vector<std::string> experiments;  ///< scenarios, each its own section
  std::string model;          ///< neuron; empty = train one on each scenario itself first
  std::string learned_model;  ///< the learned detector; empty = train one (deploy/experiments/learned.textproto)
  std::string out_dir;
  unsigned gliders = 64;
  std::vector<std::string> ekf_q;  ///< "Q_STRENGTH_SD:Q_OTHER_SD" settings of the EKF to fly as well
  bool plots = true;
};

int run_compare(const CompareCliOptions& options);

}  // namespace updraft::cli
