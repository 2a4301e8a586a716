#pragma once
/// The report of `updraft compare`: every detector on the same simulated flights of one or
/// more scenarios, open loop and closed loop, each score with its 95 % interval (bootstrap
/// over the gliders).

#include <string>
#include <vector>

#include "simulation/compare.h"

namespace updraft::report {

struct ScenarioComparison {
  const experiment::ExperimentSpec* spec = nullptr;
  std::vector<simulation::Comparison> runs;  ///< open loop, then closed loop where the scenario has it
  unsigned gliders = 0;
  std::vector<simulation::EkfTuning> ekf_tuning;  ///< the EKF at other process noises (may be empty)
};

/// Writes comparison.md, comparison.json and flights.csv (the first glider of each method,
/// of the first scenario) into `dir`.
void write_compare_report(const std::vector<ScenarioComparison>& scenarios, const std::string& dir);

/// "12.3 [10.1, 14.2]"
std::string with_interval(const simulation::Interval& i, const char* format);

}  // namespace updraft::report
