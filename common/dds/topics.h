#pragma once
/// Topic names, their types and QoS profile names: defined here once, used everywhere.

#include <string>

#include "detections.h"
#include "detectionsPubSubTypes.h"
#include "sweep.h"
#include "sweepPubSubTypes.h"
#include "updraft.h"
#include "updraftPubSubTypes.h"

namespace updraft::dds {

/// QoS profile names in deploy/dds/profiles.xml.
namespace profile {
constexpr const char* kParticipant = "updraft.participant";
constexpr const char* kRouted = "updraft.routed";
constexpr const char* kRoutedBulk = "updraft.routed_bulk";
constexpr const char* kPresence = "updraft.presence";
constexpr const char* kState = "updraft.state";
constexpr const char* kLive = "updraft.live";
constexpr const char* kLiveStates = "updraft.live_states";
constexpr const char* kDetections = "updraft.detections";
}  // namespace profile

/// Compile-time description of one topic: its name, type, PubSubType and QoS profile.
template <class T>
struct Topic;

#define UPDRAFT_TOPIC(Module, Type, topic_name, qos_profile)             \
  template <>                                                            \
  struct Topic<Module::Type> {                                           \
    using PubSubType = Module::Type##PubSubType;                         \
    static constexpr const char* kName = topic_name;                     \
    static constexpr const char* kProfile = qos_profile;                 \
  };

// The sweep's pipeline: each routed topic is written into its receiver's partition
// (partition_of below), so nothing meant for one instance reaches another.
UPDRAFT_TOPIC(sweep, ServiceStatus, "updraft/presence", profile::kPresence)
UPDRAFT_TOPIC(sweep, WorkOrder, "updraft/work_orders", profile::kRouted)
UPDRAFT_TOPIC(sweep, AirBatch, "updraft/air_samples", profile::kRouted)
UPDRAFT_TOPIC(sweep, FlightStateBatch, "updraft/flight_states", profile::kRoutedBulk)
UPDRAFT_TOPIC(sweep, RunResults, "updraft/run_results", profile::kRouted)
UPDRAFT_TOPIC(sweep, SweepProgress, "updraft/sweep_progress", profile::kState)
// Live mode.
UPDRAFT_TOPIC(msg, LiveFlightState, "updraft/live/flight_states", profile::kLiveStates)
UPDRAFT_TOPIC(msg, GliderPositionBatch, "updraft/live/positions", profile::kLive)
UPDRAFT_TOPIC(msg, LiveAirBatch, "updraft/live/air", profile::kLiveStates)
UPDRAFT_TOPIC(msg, LiveThermalField, "updraft/live/thermal_field", profile::kState)
UPDRAFT_TOPIC(msg, ThermalDetection, "updraft/detections", profile::kDetections)
UPDRAFT_TOPIC(msg, ThermalEstimate, "updraft/thermals", profile::kDetections)

#undef UPDRAFT_TOPIC

/// A topic's name and its type's registered name ("" = the IDL's own).
struct TopicNaming {
  std::string topic;
  std::string type;
};

/// ROS 2's conventions, so that a ROS 2 node can subscribe: the "rt/" topic prefix and
/// the type name "pkg::msg::dds_::Name_" (here "updraft::msg::dds_::ThermalDetection_").
inline TopicNaming ros_naming(const std::string& topic, const std::string& idl_type) {
  const auto cut = idl_type.rfind("::");
  const std::string scope = cut == std::string::npos ? "" : idl_type.substr(0, cut + 2);
  const std::string name = cut == std::string::npos ? idl_type : idl_type.substr(cut + 2);
  return {"rt/" + topic, scope + "dds_::" + name + "_"};
}

/// The partition of one process instance for the routed topic of `role` ("worker.<instance>").
inline std::string partition_of(const char* role, const std::string& instance) { return std::string(role) + "." + instance; }

}  // namespace updraft::dds
