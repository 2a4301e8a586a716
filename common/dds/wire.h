#pragma once
/// The boundary between the wire and the models: conversions of DDS samples, and the checks
/// every sample passes before use. A sample from any writer (ours or foreign) may carry NaN,
/// infinities, out-of-range values or another sweep's id; `check_*` says why it is refused.

#include <optional>
#include <string>
#include <vector>

#include "experiment/run.h"
#include "dds/topics.h"

namespace updraft::dds {

using Refusal = std::optional<std::string>;

Refusal check(const msg::DatasetRequest& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id);
Refusal check(const msg::AirBatch& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id);
Refusal check(const msg::FlightStateBatch& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id);
Refusal check(const msg::WorkOrder& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id);
Refusal check(const msg::RunResult& s, const experiment::ExperimentSpec& spec, const std::string& sweep_id);
Refusal check(const msg::WorkerStatus& s);
Refusal check(const msg::LiveFlightState& s);

/// A live flight state: what the aircraft measured, where it was and when.
msg::LiveFlightState live_state(const std::string& aircraft_id, std::uint64_t time_us, double x_m, double y_m,
                                double z_m, const physics::FlightMeasurement& m);

/// The measured quantities of a live flight state.
physics::FlightMeasurement measurement_of(const msg::LiveFlightState& s);

/// Fills the batch's per-quantity arrays from measurements.
void fill_states(msg::FlightStateBatch& batch, const std::vector<physics::FlightMeasurement>& measured);
/// The batch's measurements (check() it first: the arrays must have equal lengths).
std::vector<physics::FlightMeasurement> states_of(const msg::FlightStateBatch& batch);

inline experiment::DataSet dataset_of(std::uint8_t v) {
  return v == msg::DATASET_CONTROL ? experiment::DataSet::kControl : experiment::DataSet::kTraining;
}

}  // namespace updraft::dds
