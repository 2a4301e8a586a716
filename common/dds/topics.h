#pragma once
/// Topic names, their types and QoS profile names: defined here once, used everywhere.

#include <string>

#include "detections.h"
#include "detectionsPubSubTypes.h"
#include "updraft.h"
#include "updraftPubSubTypes.h"

namespace updraft::dds {

/// QoS profile names in deploy/dds/profiles.xml.
namespace profile {
constexpr const char* kParticipant = "updraft.participant";
constexpr const char* kBulk = "updraft.bulk";
constexpr const char* kRouted = "updraft.routed";
constexpr const char* kOrders = "updraft.orders";
constexpr const char* kPresence = "updraft.presence";
constexpr const char* kState = "updraft.state";
constexpr const char* kLive = "updraft.live";
constexpr const char* kLiveStates = "updraft.live_states";
}  // namespace profile

/// Compile-time description of one topic: its name, type, PubSubType and QoS profile.
template <class T>
struct Topic;

#define UPDRAFT_TOPIC(Type, topic_name, qos_profile)                     \
  template <>                                                            \
  struct Topic<msg::Type> {                                              \
    using PubSubType = msg::Type##PubSubType;                            \
    static constexpr const char* kName = topic_name;                     \
    static constexpr const char* kProfile = qos_profile;                 \
  };

UPDRAFT_TOPIC(DatasetRequest, "updraft/dataset_requests", profile::kBulk)
UPDRAFT_TOPIC(AirBatch, "updraft/air_samples", profile::kBulk)
UPDRAFT_TOPIC(FlightStateBatch, "updraft/flight_states", profile::kRouted)
UPDRAFT_TOPIC(WorkOrder, "updraft/work_orders", profile::kOrders)
UPDRAFT_TOPIC(RunResult, "updraft/run_results", profile::kBulk)
UPDRAFT_TOPIC(WorkerStatus, "updraft/workers", profile::kPresence)
UPDRAFT_TOPIC(SweepProgress, "updraft/sweep_progress", profile::kState)
UPDRAFT_TOPIC(LiveFlightState, "updraft/live/flight_states", profile::kLiveStates)
UPDRAFT_TOPIC(GliderPosition, "updraft/live/positions", profile::kLive)
UPDRAFT_TOPIC(LiveAir, "updraft/live/air", profile::kLiveStates)
UPDRAFT_TOPIC(ThermalDetection, "updraft/detections", profile::kLiveStates)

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

/// Partition a worker's flight-state batches go to.
inline std::string worker_partition(const std::string& worker_id) { return "worker." + worker_id; }

}  // namespace updraft::dds
