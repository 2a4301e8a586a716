#pragma once
/// The skeleton of the sweep's services (dds/service.h) with what they serve: the plan read
/// from the experiment files on their command line, checked, and the sweep id made from it.

#include <functional>
#include <string>

#include "dds/service.h"
#include "experiment/config.h"
#include "experiment/plan.h"

namespace updraft::pipeline {

/// What a service body gets: the validated plan (its first experiment as `spec`, the one
/// live modes use), its sweep id and the participant.
struct ServiceContext {
  const experiment::SweepPlan& plan;
  const experiment::ExperimentSpec& spec;
  std::string sweep_id;
  dds::Participant& participant;
  dds::StopSignal& stop;
  std::string name;      ///< --name, or <host>-<pid>
  std::string instance;  ///< this incarnation (participant GUID prefix)
};

/// dds::run_service with the plan of `options.experiments` (its air and flight-state batches
/// bounded for data-sharing when --data-sharing-runs asks for it).
int run_service(const std::string& name, const dds::ServiceOptions& options,
                const std::function<int(ServiceContext&)>& body);

/// Content hash of an experiment (the parsed file and its polar's bytes): "s-" + 16 hex.
std::string sweep_id_of(const experiment::ExperimentSpec& spec);
/// Of a plan: its one experiment's, or a hash of its variants' ids and names, in order.
std::string sweep_id_of(const experiment::SweepPlan& plan);

}  // namespace updraft::pipeline
