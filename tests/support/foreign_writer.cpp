// A foreign DDS program for the integration tests: it knows only the published IDL
// (generated types) and raw Fast DDS, none of updraft's code, and writes garbage into the
// partitions of a running sweep's farm, atmosphere and glider: NaN, infinities,
// out-of-range values, wrong lengths, another sweep's id, a result that claims to come from
// another instance, and a plausible result for a run it does not hold.
// Usage: foreign_writer MODE DOMAIN SWEEP_ID GRID_POINTS FARM ATMOSPHERE GLIDER ALPHA RUN, or
//        foreign_writer freeze DOMAIN (a secure participant that never ends a handshake, then stops)
//   MODE: "garbage" (everything) or "forge" (only the plausible forgery);
//   FARM, ATMOSPHERE, GLIDER: the instances (GUID prefixes) the services logged;
//   (ALPHA, RUN): a run not done yet, for the plausible forgery.
// Environment: FOREIGN_MATCH_S, seconds to wait for updraft's readers (default 20);
//   FOREIGN_SECURITY="IDENTITY_CA,CERT,KEY,PERMISSIONS_CA,GOVERNANCE,PERMISSIONS": join
//   under DDS-Security with these files, set by hand with the builtin plugins' properties;
//   FOREIGN_SECURITY_PLUGINS: which of them, "auth,access,crypto" by default ("auth,crypto":
//   authenticated, but presenting no permissions). Exit 3: a writer was refused locally.
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <memory>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "sweep.h"
#include "sweepPubSubTypes.h"

using namespace eprosima::fastdds::dds;

namespace {

template <class PubSubType>
DataWriter* make_writer(DomainParticipant* p, const char* topic_name, const std::string& partition) {
  TypeSupport type(new PubSubType());
  type.register_type(p);
  Topic* topic = p->create_topic(topic_name, type.get_type_name(), TOPIC_QOS_DEFAULT);
  if (!topic) return nullptr;  // access control: a topic this identity may not use
  PublisherQos pqos = PUBLISHER_QOS_DEFAULT;
  pqos.partition().push_back(partition.c_str());
  Publisher* pub = p->create_publisher(pqos);
  DataWriterQos qos = DATAWRITER_QOS_DEFAULT;
  qos.reliability().kind = RELIABLE_RELIABILITY_QOS;
  qos.history().kind = KEEP_ALL_HISTORY_QOS;
  qos.durability().kind = TRANSIENT_LOCAL_DURABILITY_QOS;
  return pub->create_datawriter(topic, qos);
}

/// Polls the writer's matched readers (this stand-alone tool keeps to the bare API).
bool wait_matched(DataWriter* w, int readers, int seconds) {
  for (int i = 0; i < seconds * 50; ++i) {
    PublicationMatchedStatus s;
    w->get_publication_matched_status(s);
    if (s.current_count >= readers) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::string own_instance(DomainParticipant* p) {
  std::string out;
  const auto& prefix = p->guid().guidPrefix;
  char hex[3];
  for (unsigned i = 0; i < prefix.size; ++i) {
    std::snprintf(hex, sizeof hex, "%02x", prefix.value[i]);
    out += hex;
  }
  return out;
}

/// FOREIGN_SECURITY's files into the builtin plugins' properties; false (said on stderr)
/// when they are not six.
bool add_security(DomainParticipantQos& pqos) {
  const char* files = std::getenv("FOREIGN_SECURITY");
  if (!files) return true;
  std::vector<std::string> f;
  std::string rest = files;
  for (std::size_t at; (at = rest.find(',')) != std::string::npos; rest.erase(0, at + 1)) f.push_back(rest.substr(0, at));
  f.push_back(rest);
  if (f.size() != 6) {
    std::fprintf(stderr, "foreign_writer: FOREIGN_SECURITY needs 6 files\n");
    return false;
  }
  const char* which = std::getenv("FOREIGN_SECURITY_PLUGINS");
  const std::string plugins = which ? which : "auth,access,crypto";
  auto& props = pqos.properties().properties();
  if (plugins.find("auth") != std::string::npos) {
    props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + f[0]);
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + f[1]);
    props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + f[2]);
  }
  if (plugins.find("access") != std::string::npos) {
    props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + f[3]);
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", "file://" + f[4]);
    props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + f[5]);
  }
  if (plugins.find("crypto") != std::string::npos) props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  return true;
}

}  // namespace

/// Whether an RTPS message carries a DATA (or DATA_FRAG) submessage of the participant
/// stateless message writer (entity 00 02 01 c3): the authentication handshake's requests,
/// replies and finals (never protected, whatever the governance says).
bool carries_handshake(const eprosima::fastrtps::rtps::CDRMessage_t& m) {
  constexpr std::uint32_t kHeader = 20, kSubHeader = 4;
  constexpr unsigned char kPad = 0x01, kInfoTs = 0x09, kData = 0x15, kDataFrag = 0x16;
  constexpr unsigned char kStatelessWriter[4] = {0x00, 0x02, 0x01, 0xc3};
  for (std::uint32_t at = kHeader; at + kSubHeader <= m.length;) {
    const unsigned char id = m.buffer[at], flags = m.buffer[at + 1];
    const std::uint32_t length = (flags & 1) ? m.buffer[at + 2] | (m.buffer[at + 3] << 8) : (m.buffer[at + 2] << 8) | m.buffer[at + 3];
    const std::uint32_t body = at + kSubHeader;
    // DATA: extra flags (2), octets to inline QoS (2), reader id (4), writer id (4)
    if ((id == kData || id == kDataFrag) && body + 12 <= m.length &&
        std::equal(kStatelessWriter, kStatelessWriter + 4, m.buffer + body + 8))
      return true;
    if (length == 0 && id != kPad && id != kInfoTs) break;  // the last submessage runs to the end
    at = body + length;
  }
  return false;
}

/// "freeze": a secure participant whose handshakes can never end, which then stops itself
/// (SIGSTOP): to its secure peers, a handshake that never ends. It sends none of its handshake
/// messages (Fast DDS's test transport drops them) from the start: a handshake takes about
/// 10 ms here, and a frozen participant that answered one before its stop had no hung pair
/// with that peer, which then never renewed (seen in CI, when the stop came late). It runs
/// 300 ms before stopping, so that every peer has its first announcements (well within the
/// 2.4 s a peer waits before it renews: a renewed peer would hear the frozen one again).
int freeze(int domain) {
  DomainParticipantQos pqos = PARTICIPANT_QOS_DEFAULT;
  // UDP only, as updraft's processes: a stopped (then killed) process leaves no /dev/shm file.
  pqos.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
  udp->messages_filter_ = [](eprosima::fastrtps::rtps::CDRMessage_t& m) { return carries_handshake(m); };
  pqos.transport().user_transports.push_back(udp);
  if (!add_security(pqos)) return 2;
  // A pair that hangs is two live participants: the frozen one's lease must not run out
  // before its peers' watch has had its say (up to 1.5 times its bound of about 3.3 s, counted from their
  // last handshake that ended).
  pqos.wire_protocol().builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(120, 0);
  DomainParticipant* p = DomainParticipantFactory::get_instance()->create_participant(domain, pqos);
  if (!p) {
    std::fprintf(stderr, "foreign_writer: no participant\n");
    return 1;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::fprintf(stderr, "foreign_writer: participant %s announced; freezing\n", own_instance(p).c_str());
  std::fflush(stderr);
  raise(SIGSTOP);
  DomainParticipantFactory::get_instance()->delete_participant(p);
  return 0;
}

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "freeze") return freeze(std::atoi(argv[2]));
  if (argc != 10 || (std::string(argv[1]) != "garbage" && std::string(argv[1]) != "forge")) {
    std::fprintf(stderr, "usage: foreign_writer garbage|forge DOMAIN SWEEP_ID GRID_POINTS FARM ATMOSPHERE GLIDER ALPHA RUN\n");
    return 2;
  }
  const bool garbage = std::string(argv[1]) == "garbage";
  ++argv;
  const int domain = std::atoi(argv[1]);
  const std::string sweep = argv[2];
  const auto grid = static_cast<std::uint32_t>(std::atoi(argv[3]));
  const std::string farm = argv[4], atmosphere = argv[5], glider = argv[6];
  const auto forged_alpha = static_cast<std::uint32_t>(std::atoi(argv[7]));
  const auto forged_run = static_cast<std::uint32_t>(std::atoi(argv[8]));
  auto* factory = DomainParticipantFactory::get_instance();
  DomainParticipantQos pqos = PARTICIPANT_QOS_DEFAULT;
  if (!add_security(pqos)) return 2;
  DomainParticipant* p = factory->create_participant(domain, pqos);
  if (!p) {
    std::fprintf(stderr, "foreign_writer: no participant\n");
    return 1;
  }
  const std::string me = own_instance(p);
  DataWriter* results = make_writer<updraft::sweep::RunResultsPubSubType>(p, "updraft/run_results", "farm." + farm);
  DataWriter* orders = make_writer<updraft::sweep::WorkOrderPubSubType>(p, "updraft/work_orders", "atmosphere." + atmosphere);
  DataWriter* air = make_writer<updraft::sweep::AirBatchPubSubType>(p, "updraft/air_samples", "glider." + glider);
  if (!results || !orders || !air) {
    std::fprintf(stderr, "foreign_writer: writer refused:%s%s%s\n", results ? "" : " run_results", orders ? "" : " work_orders",
                 air ? "" : " air_samples");
    p->delete_contained_entities();
    factory->delete_participant(p);
    return 3;
  }
  const char* match_env = std::getenv("FOREIGN_MATCH_S");
  const int match_s = match_env ? std::atoi(match_env) : 20;
  if (!wait_matched(results, 1, match_s) || !wait_matched(orders, 1, match_s) || !wait_matched(air, 1, match_s)) {
    std::fprintf(stderr, "foreign_writer: no updraft readers matched\n");
    p->delete_contained_entities();
    factory->delete_participant(p);
    return 1;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  int written = 0;

  // A route that names this process as the worker (and the farm's real instance).
  updraft::sweep::OrderRoute route;
  route.farm(farm);
  route.atmosphere(atmosphere);
  route.glider(glider);
  route.worker(me);

  auto result = [&](const std::string& id, std::uint32_t a, std::uint32_t r, std::size_t n, double odd,
                    const std::string& worker) {
    updraft::sweep::RunResults s;
    s.sweep_id(id);
    s.route(route);
    s.route().worker(worker);
    s.order_id(1);
    updraft::sweep::RunRef ref;
    ref.alpha_index(a);
    ref.run_index(r);
    s.runs({ref});
    s.grid_points(grid);
    s.outputs(std::vector<double>(n, 0.5));
    if (n > 3) s.outputs()[3] = odd;
    written += results->write(&s) ? 1 : 0;
  };
  if (!garbage) {
    // Plausible in every field, for a run not done yet, from an instance that holds nothing.
    result(sweep, forged_alpha, forged_run, grid, 0.5, me);
    results->wait_for_acknowledgments({5, 0});
    std::printf("foreign_writer: instance %s wrote %d forged result\n", me.c_str(), written);
    p->delete_contained_entities();
    factory->delete_participant(p);
    return written == 1 ? 0 : 1;
  }
  result(sweep, 1, 0, grid, nan, me);                     // NaN
  result(sweep, 1, 1, grid, inf, me);                     // infinity
  result(sweep, 1, 2, grid, 2.0, me);                     // tanh cannot give 2
  result(sweep, 999, 0, grid, 0.0, me);                   // no such alpha
  result(sweep, 1, 99999, grid, 0.0, me);                 // no such run
  result(sweep, 1, 3, grid - 1, 0.0, me);                 // wrong length
  result("s-0000000000000000", 1, 4, grid, 0.0, me);      // another sweep
  result(sweep, 1, 5, grid, 0.5, "0123456789abcdef01234567");  // speaks for another instance
  // Plausible in every field, for a run not done yet, from an instance that holds nothing.
  result(sweep, forged_alpha, forged_run, grid, 0.5, me);

  updraft::sweep::WorkOrder o;
  o.sweep_id(sweep);
  o.route(route);
  o.route().farm(me);
  o.order_id(1);
  updraft::sweep::RunRef bad;
  bad.alpha_index(999);
  o.runs({bad});
  written += orders->write(&o) ? 1 : 0;

  updraft::sweep::AirBatch b;
  b.sweep_id(sweep);
  b.route(route);
  b.route().atmosphere(me);
  b.order_id(1);
  updraft::sweep::RunRef zero;
  b.runs({zero});
  b.training_samples(2);
  b.vertical_air_m_s({nan, inf});
  b.horizontal_air_m_s({0.0, 0.0});
  written += air->write(&b) ? 1 : 0;

  for (DataWriter* w : {results, orders, air}) w->wait_for_acknowledgments({5, 0});
  std::printf("foreign_writer: instance %s wrote %d samples\n", me.c_str(), written);
  p->delete_contained_entities();
  factory->delete_participant(p);
  return written == 11 ? 0 : 1;
}
