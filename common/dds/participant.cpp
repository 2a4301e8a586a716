#include "dds/participant.h"

#include <typeinfo>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <utility>

#include "dds/security.h"
#include "dds/handshake_watch.h"
#include "dds/server_watch.h"
#include "detectionsTypeObject.h"
#include "sweepTypeObject.h"
#include "updraftTypeObject.h"
#include "util/error.h"
#include "util/subprocess.h"

namespace updraft::dds {

using namespace eprosima::fastdds::dds;

int resolve_domain_id(std::optional<int> from_command_line) {
  int id = 0;
  std::string source = "default";
  if (from_command_line) {
    id = *from_command_line;
    source = "--domain";
  } else if (const char* env = std::getenv("UPDRAFT_DOMAIN_ID"); env && *env) {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (*end != '\0') throw InputError(fmt::format("UPDRAFT_DOMAIN_ID='{}' is not an integer (allowed 0 ... 232)", env));
    id = static_cast<int>(v);
    source = "UPDRAFT_DOMAIN_ID";
  }
  if (id < 0 || id > 232) throw InputError(fmt::format("{}: domain id {} is out of range; allowed 0 ... 232", source, id));
  return id;
}

std::string instance_id(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
  std::string out;
  out.reserve(2 * prefix.size);
  for (unsigned i = 0; i < prefix.size; ++i) out += fmt::format("{:02x}", prefix.value[i]);
  return out;
}

std::string Participant::instance() const { return instance_id(participant_->guid().guidPrefix); }

std::string resolve_profiles_file(const std::string& from_command_line) {
  if (!from_command_line.empty()) return from_command_line;
  if (const char* env = std::getenv("FASTRTPS_DEFAULT_PROFILES_FILE"); env && *env) return env;
  return std::string(UPDRAFT_SOURCE_DIR) + "/deploy/dds/profiles.xml";
}

bool announce_types_from_environment() {
  const char* v = std::getenv("UPDRAFT_ANNOUNCE_TYPES");
  return v && std::string(v) == "1";
}

/// Announced by every updraft participant: its process, "host/pid" (dds/handshake_watch.h).
constexpr const char* kProcessProperty = "updraft.process";

static std::string process_key() { return fmt::format("{}/{}", host_name(), getpid()); }

/// What the participant hears of its peers' discovery and authentication, for the
/// handshake watch. Called on Fast DDS's threads.
class Participant::Watcher : public DomainParticipantListener {
 public:
  void on_participant_discovery(DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
    const std::string peer = instance_id(info.info.m_guid.guidPrefix);
    const bool secure = !info.info.identity_token_.class_id().empty();
    std::string process;
    for (const auto& property : info.info.m_properties) {
      if (property.first() == kProcessProperty) process = property.second();
    }
    std::lock_guard lock(mutex);
    switch (info.status) {
      case Status::DISCOVERED_PARTICIPANT:
        spdlog::debug("participant {} discovered{}", peer, secure ? " (secure: handshake starts)" : "");
        watch.discovered(peer, secure, HandshakeWatch::Clock::now(), process);
        if (client) servers.discovered(peer);
        break;
      case Status::REMOVED_PARTICIPANT:
      case Status::DROPPED_PARTICIPANT:
        spdlog::debug("participant {} {}", peer, info.status == Status::REMOVED_PARTICIPANT ? "removed" : "dropped (lease expired)");
        watch.removed(peer);
        if (client) servers.removed(peer, ServerWatch::Clock::now());
        break;
      default: break;
    }
  }
  void onParticipantAuthentication(DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    const std::string peer = instance_id(info.guid.guidPrefix);
    const bool authorised = info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT;
    spdlog::debug("participant {} {}", peer, authorised ? "authenticated" : "refused by authentication");
    std::lock_guard lock(mutex);
    watch.settled(peer, HandshakeWatch::Clock::now(), authorised);
  }
  void on_subscriber_discovery(DomainParticipant*, eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ReaderDiscoveryInfo;
    std::ostringstream guid;
    guid << info.info.guid();
    const std::pair<std::string, std::string> reader{instance_id(info.info.guid().guidPrefix), guid.str()};
    std::lock_guard lock(mutex);
    auto& of_topic = readers[info.info.topicName().to_string()];
    if (info.status == Status::DISCOVERED_READER) of_topic.insert(reader);
    if (info.status == Status::REMOVED_READER) of_topic.erase(reader);
  }
  mutable std::mutex mutex;
  HandshakeWatch watch;
  ServerWatch servers;
  bool client = false;  ///< a Discovery Server's client: `servers` is watched
  /// Readers discovered, by topic: (their participant's instance, their GUID).
  std::map<std::string, std::set<std::pair<std::string, std::string>>> readers;
};

std::optional<std::chrono::milliseconds> Participant::server_lost_for(std::chrono::milliseconds bound) const {
  std::lock_guard lock(watcher_->mutex);
  return watcher_->servers.lost_for(ServerWatch::Clock::now(), bound);
}

bool Participant::has_server() const {
  std::lock_guard lock(watcher_->mutex);
  return watcher_->servers.known();
}

std::optional<HandshakeWatch::Stall> Participant::stalled_peer(std::chrono::milliseconds bound) const {
  if (!secure_) return std::nullopt;
  std::lock_guard lock(watcher_->mutex);
  return watcher_->watch.stalled(HandshakeWatch::Clock::now(), bound);
}

int Participant::remote_readers(const std::string& topic) const {
  const std::string self = instance();
  std::lock_guard lock(watcher_->mutex);
  const auto it = watcher_->readers.find(topic);
  if (it == watcher_->readers.end()) return 0;
  int n = 0;
  for (const auto& [participant, guid] : it->second) n += participant != self;
  return n;
}

std::size_t Participant::handshakes_settled() const {
  std::lock_guard lock(watcher_->mutex);
  return watcher_->watch.settled_count();
}

Participant::Participant(int domain_id, const std::string& profiles_file, const std::string& name,
                         const SecurityFiles* security)
    : watcher_(std::make_unique<Watcher>()),
      domain_id_(domain_id),
      announce_types_(announce_types_from_environment()),
      secure_(security != nullptr) {
  if (security && domain_id > kMaxSecureDomain) {
    throw InputError(fmt::format("DDS domain {}: secure processes run on domains 0 ... {} (the governance and "
                                 "permissions grant no more: Cyclone DDS refuses a document naming a higher id)",
                                 domain_id, kMaxSecureDomain));
  }
  // spdlog's registry is made on first use; made here, before the first participant starts
  // Fast DDS's threads (which log from our listeners), they all see it made. Made lazily on
  // one of them, the others would find it through the uninstrumented library's static guard
  // alone, which ThreadSanitizer cannot see (it reported a race on the logger's level).
  (void)spdlog::default_logger_raw();
  auto* factory = DomainParticipantFactory::get_instance();
  if (!std::filesystem::is_regular_file(profiles_file)) {
    throw InputError(fmt::format("{}: QoS profiles file not found", profiles_file));
  }
  if (factory->load_XML_profiles_file(profiles_file) != ReturnCode_t::RETCODE_OK) {
    throw InputError(fmt::format("{}: not a valid Fast DDS profiles file", profiles_file));
  }
  // Type objects let discovering tools (and other vendors' type lookup) see our types.
  registerupdraftTypes();
  registerdetectionsTypes();
  registersweepTypes();
  DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile("updraft.participant", qos) != ReturnCode_t::RETCODE_OK) {
    throw InputError(fmt::format("{}: has no participant profile 'updraft.participant'", profiles_file));
  }
  qos.name(name);
  qos.properties().properties().emplace_back(kProcessProperty, process_key(), true);
  if (security) {
    const char* server = std::getenv("ROS_DISCOVERY_SERVER");
    if ((server && *server) ||
        qos.wire_protocol().builtin.discovery_config.discoveryProtocol != eprosima::fastrtps::rtps::DiscoveryProtocol_t::SIMPLE) {
      throw InputError("DDS-Security does not work with a Discovery Server in Fast DDS 2.9.1: use unicast initial peers "
                       "(updraft dds-profile --peers) or multicast, and unset ROS_DISCOVERY_SERVER");
    }
    check_security_files(*security);
    for (const auto& [key, value] : security_properties(*security)) qos.properties().properties().emplace_back(key, value);
  }
  {
    // A client by its profile, or by ROS_DISCOVERY_SERVER (which Fast DDS reads for a
    // participant of simple discovery). A server's own peers are not its servers.
    using eprosima::fastrtps::rtps::DiscoveryProtocol_t;
    const auto protocol = qos.wire_protocol().builtin.discovery_config.discoveryProtocol;
    // As Fast DDS decides it: the variable or FASTDDS_ENVIRONMENT_FILE, a list not empty.
    eprosima::fastrtps::rtps::RemoteServerList_t from_environment;
    const bool environment_servers =
        eprosima::fastdds::rtps::load_environment_server_info(from_environment) && !from_environment.empty();
    std::set<std::string> servers;
    for (const auto& s : qos.wire_protocol().builtin.discovery_config.m_DiscoveryServers) {
      servers.insert(instance_id(s.guidPrefix));
    }
    watcher_->servers = ServerWatch(std::move(servers));
    watcher_->client = protocol == DiscoveryProtocol_t::CLIENT || protocol == DiscoveryProtocol_t::SUPER_CLIENT ||
                       (protocol == DiscoveryProtocol_t::SIMPLE && environment_servers);
  }
  // The listener hears participant discovery and authentication only (StatusMask none: no
  // entity's status reaches it).
  participant_ = factory->create_participant(domain_id, qos, watcher_.get(), StatusMask::none());
  if (!participant_) {
    throw std::runtime_error(security ? fmt::format("Fast DDS refused the security configuration on domain {} (its own "
                                                    "log above); the files passed updraft's checks",
                                                    domain_id)
                                      : fmt::format("cannot create a DDS participant on domain {}", domain_id));
  }
  std::lock_guard lock(watcher_->mutex);
  watcher_->watch.set_self(instance());
}

Participant::~Participant() {
  if (participant_) {
    participant_->set_listener(nullptr);
    participant_->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

Topic* Participant::topic(const std::string& name, TopicDataType* type) {
  std::lock_guard lock(mutex_);
  const std::string kind = typeid(*type).name();
  if (auto it = topics_.find(name); it != topics_.end()) {
    delete type;
    if (topic_kinds_[name] != kind) {
      throw std::logic_error(fmt::format("topic {} is made in this participant with a type of class {}; a reader or "
                                         "writer with one of class {} cannot share it",
                                         name, topic_kinds_[name], kind));
    }
    return it->second;
  }
  // Type information in discovery makes Cyclone DDS 0.10 refuse every endpoint ("pid 75
  // (TYPE_INFORMATION) invalid") and crashes Fast DDS 2.9.1's Discovery Server: off unless
  // asked for (Fast DDS-only deployments whose tools discover types).
  type->auto_fill_type_information(announce_types_);
  type->auto_fill_type_object(announce_types_);
  TypeSupport support(type);
  if (participant_->register_type(support) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error(fmt::format("cannot register DDS type {}", support.get_type_name()));
  }
  Topic* t = participant_->create_topic(name, support.get_type_name(), TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error(fmt::format("cannot create DDS topic {}", name));
  topics_[name] = t;
  topic_kinds_[name] = kind;
  return t;
}

void Participant::bound_type(const std::string& name, std::uint32_t max_bytes) {
  std::lock_guard lock(mutex_);
  if (topics_.count(name) > 0) throw std::logic_error(fmt::format("bound_type: topic {} is already made", name));
  type_bounds_[name] = max_bytes;
}

std::optional<std::uint32_t> Participant::type_bound(const std::string& name) const {
  std::lock_guard lock(mutex_);
  if (auto it = type_bounds_.find(name); it != type_bounds_.end()) return it->second;
  return std::nullopt;
}

}  // namespace updraft::dds
