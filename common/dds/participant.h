#pragma once
/// One DDS participant per process: domain selection, QoS profiles, type and topic
/// registration. Readers and writers are made through pubsub.h.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/GuidPrefix_t.hpp>

#include "dds/handshake_watch.h"

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace updraft::dds {

/// Domain id from `--domain` if given, else UPDRAFT_DOMAIN_ID, else 0. Throws InputError
/// outside 0 ... 232 (the range RTPS maps to UDP ports).
int resolve_domain_id(std::optional<int> from_command_line);

/// A GUID prefix as 24 hex digits: the id of one process instance (one participant).
std::string instance_id(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix);

/// The QoS profiles file: `--qos` if given, else FASTRTPS_DEFAULT_PROFILES_FILE, else the
/// project's deploy/dds/profiles.xml.
std::string resolve_profiles_file(const std::string& from_command_line);

/// True when UPDRAFT_ANNOUNCE_TYPES=1: endpoints then announce their type information and
/// type objects in discovery (XTypes type lookup for Fast DDS tools), which other vendors'
/// readers and Fast DDS 2.9.1's Discovery Server do not survive. Default off.
bool announce_types_from_environment();

struct SecurityFiles;

/// The highest domain id a secure participant may use: what our governance and permissions
/// grant (security.cpp), the most Cyclone DDS's access control accepts.
constexpr int kMaxSecureDomain = 230;

class Participant {
 public:
  /// With `security`, the files are checked first (check_security_files: one line naming
  /// the file and the reason) and the participant authenticates, is access-controlled and
  /// encrypts (DDS-Security's builtin plugins). Fast DDS 2.9.1's security does not work
  /// with a Discovery Server: refused, use unicast initial peers.
  Participant(int domain_id, const std::string& profiles_file, const std::string& name,
              const SecurityFiles* security = nullptr);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  int domain_id() const { return domain_id_; }
  bool secure() const { return secure_; }
  /// This process instance: the participant's GUID prefix, new at every start.
  std::string instance() const;
  /// The topic of that name, registering its type the first time (takes `type`). A topic
  /// made with one kind of type (a generated type, a bounded one, a dynamic one) is not
  /// given to a reader or writer of another: that throws std::logic_error, as the samples
  /// it would take are made by the first one's code.
  eprosima::fastdds::dds::Topic* topic(const std::string& name, eprosima::fastdds::dds::TopicDataType* type);

  /// Gives the type of topic `name` a bound: no sample of it serializes to more than
  /// `max_bytes` (encapsulation included). Fast DDS then delivers it by data-sharing to
  /// readers on this host that bound it too (DDS-Security and other hosts keep UDP), and a
  /// writer refuses a larger sample. Call it before the topic's first reader or writer is
  /// made; throws std::logic_error after. pubsub.h reads it when it makes the type.
  void bound_type(const std::string& name, std::uint32_t max_bytes);
  /// The bound given to topic `name`'s type, if any.
  std::optional<std::uint32_t> type_bound(const std::string& name) const;

  /// A secure peer (its participant's GUID prefix) whose DDS-Security handshake with this
  /// participant has not ended, while no other handshake of it ended either, for `bound`
  /// (longer with many pending, and where the peer has the lower id: dds/handshake_watch.h); nullopt without
  /// security.
  std::optional<HandshakeWatch::Stall> stalled_peer(std::chrono::milliseconds bound) const;
  /// How long since this participant lost the last Discovery Server it had, when it has
  /// none now and that was more than `bound` ago (Fast DDS 2.9.1 never registers with it
  /// again: dds/server_watch.h); nullopt otherwise, and without a server.
  std::optional<std::chrono::milliseconds> server_lost_for(std::chrono::milliseconds bound) const;
  /// A Discovery Server's client that knows a server now.
  bool has_server() const;
  /// Secure peers whose handshake has ended (authorised or refused).
  std::size_t handshakes_settled() const;
  /// Readers of the DDS topic `topic` that other participants have, as endpoint discovery
  /// announced them (on any partition; readers not yet matched with any writer count too).
  int remote_readers(const std::string& topic) const;

 private:
  class Watcher;
  std::unique_ptr<Watcher> watcher_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  int domain_id_ = 0;
  bool announce_types_ = false;
  bool secure_ = false;
  mutable std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::map<std::string, std::string> topic_kinds_;  ///< topic -> the class of its type (typeid)
  std::map<std::string, std::uint32_t> type_bounds_;
};

}  // namespace updraft::dds
