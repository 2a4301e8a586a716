#pragma once
/// Runs of one alpha flown as a sweep flies them, ready for experiment::train_and_evaluate:
/// each run's training air and flight, and the alpha's control inputs, held here for the
/// views the runs' data point into.

#include <cstdint>
#include <vector>

#include "experiment/run.h"

namespace updraft::test {

struct FlownRuns {
  FlownRuns(const experiment::ExperimentSpec& spec, std::size_t alpha, std::uint32_t count)
      : control(experiment::input_matrix(spec.features, experiment::control_flight(spec, alpha),
                                         spec.w_eval_m_s.size())) {
    using experiment::DataSet;
    for (std::uint32_t r = 0; r < count; ++r) {
      air.push_back(experiment::generate_air(spec, {alpha, r}, DataSet::kTraining));
      flown.push_back(experiment::fly(spec, {alpha, r}, DataSet::kTraining, air.back()));
    }
    for (std::uint32_t r = 0; r < count; ++r) {
      runs.push_back({{alpha, r}, air[r].vertical_m_s.data(), air[r].vertical_m_s.size(),
                      experiment::FlightView::of(flown[r]), &control});
    }
  }
  FlownRuns(const FlownRuns&) = delete;  // the runs point into this one
  FlownRuns& operator=(const FlownRuns&) = delete;

  Eigen::MatrixXd control;
  std::vector<experiment::AirSet> air;
  std::vector<std::vector<physics::FlightMeasurement>> flown;
  std::vector<experiment::RunData> runs;
};

}  // namespace updraft::test
