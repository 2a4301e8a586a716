#pragma once
/// The sweep's three pipeline stages as specs of the one template (pipeline/stage.h); their
/// services only wire them to a participant. Each spec keeps a reference to the plan.

#include <Eigen/Dense>

#include <map>
#include <string>

#include "pipeline/stage.h"
#include "farm/worker_book.h"

namespace updraft::pipeline {

/// Work order -> the air's truth for its runs' training sets and its control sets, to the
/// glider of its route.
StageSpec<sweep::WorkOrder, sweep::AirBatch> atmosphere_stage(const experiment::SweepPlan& plan);

/// Air -> what the aircraft measures flying through it, with the teacher values, to the
/// worker of its route.
StageSpec<sweep::AirBatch, sweep::FlightStateBatch> glider_stage(const experiment::SweepPlan& plan);

using WorkerStageSpec = StageSpec<sweep::FlightStateBatch, sweep::RunResults, farm::WorkerBook>;

/// Flight states -> each run trained and evaluated, to the farm of its route. The orders
/// wait in a farm::WorkerBook for their control sets; an order trains lane group by lane
/// group (a stop is honoured between groups), and the raw inputs of each alpha's control
/// set are built once.
class WorkerTraining {
 public:
  /// `instance`: this worker's, named in the results' route. Outlives the spec.
  WorkerTraining(const experiment::SweepPlan& plan, std::string instance, unsigned lanes);
  WorkerStageSpec spec();
  /// Fills `out` with the order's results; false when a stop was requested between groups.
  bool compute(const farm::OrderData& o, sweep::RunResults& out, const farm::WorkerBook& book, StageSteps& steps);

 private:
  const Eigen::MatrixXd& control_inputs(const experiment::ExperimentSpec& spec, const farm::WorkerBook& book,
                                        std::size_t alpha_index);

  const experiment::SweepPlan& plan_;
  const std::string instance_;
  const unsigned lanes_;
  std::map<std::size_t, Eigen::MatrixXd> control_inputs_;
};

}  // namespace updraft::pipeline
