#pragma once
/// One DDS participant per process: domain selection, QoS profiles, type and topic
/// registration. Readers and writers are made through pubsub.h.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <map>
#include <mutex>
#include <optional>
#include <string>

namespace updraft::dds {

/// Domain id from `--domain` if given, else UPDRAFT_DOMAIN_ID, else 0. Throws InputError
/// outside 0 ... 232 (the range RTPS maps to UDP ports).
int resolve_domain_id(std::optional<int> from_command_line);

/// The QoS profiles file: `--qos` if given, else FASTRTPS_DEFAULT_PROFILES_FILE, else the
/// project's deploy/dds/profiles.xml.
std::string resolve_profiles_file(const std::string& from_command_line);

class Participant {
 public:
  Participant(int domain_id, const std::string& profiles_file, const std::string& name);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  int domain_id() const { return domain_id_; }
  /// The topic of that name, registering its type the first time.
  eprosima::fastdds::dds::Topic* topic(const std::string& name, eprosima::fastdds::dds::TopicDataType* type);

 private:
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  int domain_id_ = 0;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
};

}  // namespace updraft::dds
