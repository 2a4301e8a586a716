#pragma once
/// Live mode's models built from the experiment file: the thermal field and the route.

#include <cstdint>
#include <vector>

#include "experiment/config.h"
#include "physics/flight.h"
#include "physics/thermals.h"

namespace updraft::simulation {

/// The live block's field, its random thermals placed by its own seed.
physics::ThermalField make_thermal_field(const experiment::ExperimentSpec& spec);
/// The same field's kind with its random thermals placed by `seed` (a field afresh: each
/// flight of a training, validation or benchmark set has its own); thermals placed by hand
/// stay where they are.
physics::ThermalField make_thermal_field(const experiment::ExperimentSpec& spec, std::uint64_t seed);
std::vector<physics::RouteLeg> make_route(const experiment::ExperimentSpec& spec);

}  // namespace updraft::simulation
