#pragma once
/// The checks every sample of the transport's own topics passes before use (presence and
/// the live flight), and the live flight's conversions. A sample from any writer (ours or
/// foreign) may carry NaN, infinities, out-of-range values, or speak for an instance that is
/// not its writer's; `check` says why it is refused (nullopt: fine). The sweep's samples are
/// checked against their plan by the pipeline (pipeline/wire.h), with the helpers below.

#include <cstdint>
#include <string>
#include <vector>

#include "dds/pubsub.h"
#include "dds/topics.h"
#include "farm/presence.h"
#include "physics/sensors.h"

namespace updraft::dds {

/// Largest speed (m/s) any field may carry; beyond it a sample is nonsense for a glider.
constexpr double kMaxSpeed_m_s = 200.0;
/// Largest air speed (m/s) any field of the air may carry.
constexpr double kMaxAir_m_s = 50.0;

/// `sender`: the instance that wrote the sample (sender_instance(info)); a sample names the
/// instance that sent it (status.instance; the pipeline's route fields) and must be telling
/// the truth: refused where `named` (the sample's `field`) is another.
Refusal check_sender(const std::string& named, const char* field, const std::string& sender);
/// Refused where a value of `field` is not finite or beyond +-`limit`.
Refusal check_values(const std::vector<double>& v, double limit, const char* field);

Refusal check(const sweep::ServiceStatus& s, const std::string& sender);
Refusal check(const msg::LiveFlightState& s);
Refusal check(const msg::ThermalDetection& d);
Refusal check(const msg::ThermalEstimate& e);
Refusal check(const msg::GliderPositionBatch& s);
Refusal check(const msg::LiveAirBatch& s);
Refusal check(const msg::LiveThermalField& s);

farm::Member member_of(const sweep::ServiceStatus& s);

/// A live flight state: what the aircraft measured, where it was and when.
msg::LiveFlightState live_state(const std::string& aircraft_id, std::uint64_t time_us, double x_m, double y_m,
                                double z_m, const physics::FlightMeasurement& m);

/// The measured quantities of a live flight state.
physics::FlightMeasurement measurement_of(const msg::LiveFlightState& s);

}  // namespace updraft::dds
