#pragma once
/// Live mode's models built from the experiment file: the thermal field and the route.

#include <vector>

#include "experiment/config.h"
#include "physics/flight.h"
#include "physics/thermals.h"

namespace updraft::experiment {

physics::ThermalField make_thermal_field(const ExperimentSpec& spec);
std::vector<physics::RouteLeg> make_route(const ExperimentSpec& spec);

}  // namespace updraft::experiment
