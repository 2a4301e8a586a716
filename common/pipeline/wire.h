#pragma once
/// The boundary between the sweep's samples and its models: the checks every work order,
/// air batch, flight-state batch and run result passes against the plan before use, and
/// the model calls that fill them (the atmosphere's air, the glider's flight). A sample from
/// any writer (ours or foreign) may carry NaN, infinities, out-of-range values, another
/// sweep's id, or speak for an instance that is not its writer's; `check` says why it is
/// refused (nullopt: fine).

#include <cstdint>
#include <string>
#include <vector>

#include "dds/wire.h"
#include "experiment/order.h"
#include "experiment/plan.h"
#include "experiment/run.h"
#include "farm/coordinator.h"
#include "farm/worker_book.h"

namespace updraft::pipeline {

using dds::Refusal;

/// Sweep samples are checked against the plan: their alpha indices count over its variants,
/// and all runs and control sets of one sample are of one variant, whose shapes apply.
/// `sender`: the instance that wrote the sample (dds::sender_instance(info)); a sample names
/// the instance that sent it (route.farm for orders, route.atmosphere for air, route.glider
/// for flight states, route.worker for results) and must be telling the truth.
Refusal check(const sweep::WorkOrder& s, const experiment::SweepPlan& plan, const std::string& sweep_id,
              const std::string& sender);
Refusal check(const sweep::AirBatch& s, const experiment::SweepPlan& plan, const std::string& sweep_id,
              const std::string& sender);
Refusal check(const sweep::FlightStateBatch& s, const experiment::SweepPlan& plan, const std::string& sweep_id,
              const std::string& sender);
Refusal check(const sweep::RunResults& s, const experiment::SweepPlan& plan, const std::string& sweep_id,
              const std::string& sender);

std::vector<experiment::RunKey> runs_of(const std::vector<sweep::RunRef>& refs);
std::vector<sweep::RunRef> refs_of(const std::vector<experiment::RunKey>& runs);

/// The air's truth for an order: its runs' training sets, then its control sets (check()
/// the order first).
void fill_air(sweep::AirBatch& batch, const experiment::SweepPlan& plan);
/// Flies an order's air: fills the teacher and the measured states (check() the air first).
void fill_flight(sweep::FlightStateBatch& out, const sweep::AirBatch& air, const experiment::SweepPlan& plan);
/// The variant of a checked sample's runs.
std::size_t variant_of(const std::vector<sweep::RunRef>& runs, const experiment::SweepPlan& plan);
/// What a worker needs from a flight-state batch (check() it first): its arrays are moved
/// into the order's buffers, which the order's views point into (`b` is left empty).
farm::OrderData order_data_of(sweep::FlightStateBatch&& b);

/// The largest air batch and flight-state batch, serialized (encapsulation included), of an
/// order of up to `max_runs` runs of any of the plan's variants carrying the control set of
/// every alpha of its variant, with route instances of up to 64 characters: the bounds of
/// the bulk types under data-sharing (dds::Participant::bound_type). Throws InputError when
/// such an order would not fit in 2 GiB.
struct BulkBounds {
  std::uint32_t air_bytes = 0;
  std::uint32_t flight_bytes = 0;
};
BulkBounds bulk_bounds(const experiment::SweepPlan& plan, std::size_t max_runs, const std::string& sweep_id);

}  // namespace updraft::pipeline
