// websocketpp over standalone asio (Debian's libasio-dev), not Boost's.
#define ASIO_STANDALONE
#include "bridge.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <future>
#include <map>
#include <mutex>
#include <thread>
#include <memory>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "dds/catalogue.h"
#include "dds/security.h"
#include "dds/service.h"
#include "foxglove/protocol.h"
#include "idl_texts.h"
#include "util/error.h"
#include "util/wall_clock.h"

namespace updraft::cli {
namespace {

using Server = websocketpp::server<websocketpp::config::asio>;
using Handle = websocketpp::connection_hdl;

/// Samples waiting for the socket thread at most; beyond, new ones are dropped and counted
/// (the bridge's memory stays bounded when DDS delivers faster than it can serve).
constexpr std::uint64_t kMaxPendingSamples = 200000;
constexpr std::size_t kMaxClientMessageBytes = 1 << 20;
constexpr const char* kLocationTopic = "/updraft/location";
constexpr const char* kSceneTopic = "/updraft/scene";

}  // namespace

struct FoxgloveBridge::Impl {
  struct Client {
    foxglove::Subscriptions subscriptions;
    std::string peer;
  };

  Impl(dds::Participant& participant, const BridgeOptions& o) : options(o), scene_timer(io) {
    server.clear_access_channels(websocketpp::log::alevel::all);
    server.clear_error_channels(websocketpp::log::elevel::all);
    server.init_asio(&io);
    server.set_reuse_addr(true);
    server.set_max_message_size(kMaxClientMessageBytes);
    server.set_close_handshake_timeout(2000);  // ms a closed client has to answer before it is cut
    server.set_validate_handler([this](Handle h) { return validate(h); });
    server.set_open_handler([this](Handle h) { open(h); });
    server.set_close_handler([this](Handle h) { clients.erase(h); });
    server.set_fail_handler([this](Handle h) { clients.erase(h); });
    server.set_message_handler([this](Handle h, Server::message_ptr m) { receive(h, m); });
    try {
      asio::error_code ec;
      const auto address = asio::ip::make_address(options.bind, ec);
      if (ec) throw InputError(fmt::format("foxglove bridge: --bind '{}' is not an IP address", options.bind));
      server.listen(asio::ip::tcp::endpoint(address, static_cast<unsigned short>(options.port)));
      server.start_accept();
      port = server.get_local_endpoint(ec).port();
    } catch (const websocketpp::exception& e) {
      throw InputError(fmt::format("foxglove bridge: cannot listen on {}:{} ({})", options.bind, options.port, e.what()));
    }
    // The derived channels are there from the start; DDS topics once a sample shows them.
    location_channel = add_channel({0, kLocationTopic, "json", foxglove::kLocationFixSchemaName,
                                    foxglove::location_fix_schema(), "jsonschema"});
    scene_channel = add_channel({0, kSceneTopic, "json", foxglove::kSceneUpdateSchemaName,
                                 foxglove::scene_update_schema(), "jsonschema"});
    std::vector<const dds::CatalogueTopic*> chosen;
    if (options.topics.empty()) {
      for (const auto& t : dds::catalogue()) {
        if (!t.routed) chosen.push_back(&t);
      }
    }
    for (const auto& n : options.topics) chosen.push_back(&dds::catalogue_topic(n));
    for (const auto* t : chosen) {
      readers.push_back(std::make_unique<dds::RawReader>(participant, *t, [this, t](const dds::RawSample& s) {
        if (pending.fetch_add(1) >= kMaxPendingSamples) {
          pending.fetch_sub(1);
          samples_dropped.fetch_add(1);
          return;
        }
        asio::post(io, [this, t, s, at = util::unix_time_ns()] {
          pending.fetch_sub(1);
          deliver(*t, s, at);
        });
      }));
    }
    schedule_scene();
    thread = std::thread([this] {
      // A handler that throws (it should not) is logged and the loop goes on serving.
      while (true) {
        try {
          io.run();
          return;
        } catch (const std::exception& e) {
          spdlog::error("foxglove bridge: {}", e.what());
        }
      }
    });
  }

  ~Impl() {
    readers.clear();  // no more DDS callbacks
    asio::post(io, [this] {
      asio::error_code ec;
      server.stop_listening(ec);
      for (auto& [h, c] : clients) server.close(h, websocketpp::close::status::going_away, "bridge stopping", ec);
      clients.clear();
      // The close frames have a moment to go out; a client that does not answer is cut.
      scene_timer.cancel();
      scene_timer.expires_after(std::chrono::milliseconds(300));
      scene_timer.async_wait([this](const asio::error_code&) { io.stop(); });
      stopping = true;
    });
    thread.join();
  }

  // ---- On the socket thread from here on -------------------------------------------------

  bool validate(Handle h) {
    if (stopping) return false;
    auto con = server.get_con_from_hdl(h);
    for (const auto& p : con->get_requested_subprotocols()) {
      if (p == foxglove::kSubprotocol) {
        con->select_subprotocol(p);
        return true;
      }
    }
    spdlog::warn("foxglove bridge: refused {}: it did not ask for the subprotocol {}", con->get_remote_endpoint(),
                 foxglove::kSubprotocol);
    return false;
  }

  void open(Handle h) {
    auto con = server.get_con_from_hdl(h);
    clients[h].peer = con->get_remote_endpoint();
    ++counts.clients_served;
    spdlog::info("foxglove bridge: client {} connected", clients[h].peer);
    send_text(h, foxglove::server_info("updraft", session_id));
    std::vector<foxglove::Channel> all;
    for (const auto& [id, c] : channels) all.push_back(c);
    send_text(h, foxglove::advertise(all));
  }

  void receive(Handle h, Server::message_ptr m) {
    auto it = clients.find(h);
    if (it == clients.end()) return;
    if (m->get_opcode() != websocketpp::frame::opcode::text) {
      drop(h, "sent binary data; this server accepts no client publishing");
      return;
    }
    try {
      const auto message = foxglove::parse_client_message(m->get_payload());
      std::vector<std::string> warnings;
      if (const auto* s = std::get_if<foxglove::Subscribe>(&message)) warnings = it->second.subscriptions.apply(*s, channels);
      if (const auto* u = std::get_if<foxglove::Unsubscribe>(&message)) warnings = it->second.subscriptions.apply(*u);
      if (const auto* x = std::get_if<foxglove::Unsupported>(&message)) {
        warnings.push_back(fmt::format("op \"{}\" is not offered by this server", x->op));
      }
      for (const auto& w : warnings) send_text(h, foxglove::status(foxglove::Level::kWarning, w));
    } catch (const foxglove::ProtocolError& e) {
      drop(h, fmt::format("protocol error: {}", e.what()));
    }
  }

  /// Forgets a client and closes its connection: with a close frame that says why, or, for
  /// one that does not read (its close frame would wait behind its backlog), at once.
  void drop(Handle h, const std::string& why, bool cut = false) {
    const auto it = clients.find(h);
    if (it == clients.end()) return;
    spdlog::warn("foxglove bridge: dropped client {}: {}", it->second.peer, why);
    ++counts.clients_dropped;
    clients.erase(it);
    asio::error_code ec;
    if (cut) {
      if (auto con = server.get_con_from_hdl(h, ec); !ec) con->terminate(websocketpp::lib::error_code());
      return;
    }
    // A close frame's reason is at most 123 bytes.
    server.close(h, websocketpp::close::status::policy_violation, why.substr(0, 120), ec);
  }

  void send_text(Handle h, const std::string& text) { send(h, text, websocketpp::frame::opcode::text); }

  /// Sends unless the client's backlog is over the bound, in which case it is dropped.
  void send(Handle h, const std::string& bytes, websocketpp::frame::opcode::value op) {
    asio::error_code ec;
    auto con = server.get_con_from_hdl(h, ec);
    if (ec) {
      clients.erase(h);
      return;
    }
    if (con->get_buffered_amount() > options.max_client_backlog_bytes) {
      drop(h,
           fmt::format("reads too slowly ({} bytes waiting, bound {})", con->get_buffered_amount(),
                       options.max_client_backlog_bytes),
           /*cut=*/true);
      return;
    }
    if (con->send(bytes, op)) clients.erase(h);  // an error_code that is set: the connection is gone
  }

  std::uint32_t add_channel(foxglove::Channel c) {
    c.id = next_channel_id++;
    channels[c.id] = c;
    const std::string text = foxglove::advertise({c});
    for (const auto& h : handles()) send_text(h, text);  // (send may drop a client)
    return c.id;
  }

  std::vector<Handle> handles() const {
    std::vector<Handle> out;
    for (const auto& [h, client] : clients) out.push_back(h);
    return out;
  }

  /// Sends `payload` on `channel` to every client subscribed to it.
  void publish(std::uint32_t channel, const std::string& payload, std::uint64_t at_ns) {
    // Copy the handles first: send() may drop a client.
    std::vector<std::pair<Handle, std::vector<std::uint32_t>>> to;
    for (auto& [h, client] : clients) {
      auto subs = client.subscriptions.to(channel);
      if (!subs.empty()) to.emplace_back(h, std::move(subs));
    }
    for (const auto& [h, subs] : to) {
      for (const auto sub : subs) {
        if (!clients.count(h)) break;
        send(h, foxglove::message_frame(sub, at_ns, payload), websocketpp::frame::opcode::binary);
        ++counts.frames_sent;
      }
    }
  }

  bool subscribed(std::uint32_t channel) const {
    for (const auto& [h, client] : clients) {
      if (!client.subscriptions.to(channel).empty()) return true;
    }
    return false;
  }

  void deliver(const dds::CatalogueTopic& topic, const dds::RawSample& s, std::uint64_t at_ns) {
    auto channel = channel_of_topic.find(topic.topic);
    if (channel == channel_of_topic.end()) {
      const auto id = add_channel({0, topic.topic, "cdr", topic.type, idl::text(topic.idl_stem), "omgidl"});
      channel = channel_of_topic.emplace(topic.topic, id).first;
      spdlog::info("foxglove bridge: advertised {} (channel {})", topic.topic, id);
    }
    // Stamped with when its writer wrote it (received, for a writer that gave no stamp): the
    // time Foxglove shows, and the same on a recording played back.
    const std::uint64_t stamp_ns = s.source_time_ns != 0 ? s.source_time_ns : at_ns;
    publish(channel->second, s.cdr, stamp_ns);
    derive(topic, s, stamp_ns);
  }

  /// Feeds the derived channels from the samples they are made of.
  void derive(const dds::CatalogueTopic& topic, const dds::RawSample& s, std::uint64_t at_ns) {
    if (topic.type == "updraft::msg::LiveFlightState") {
      msg::LiveFlightState f;
      if (!dds::decode_cdr(s.cdr, f)) return;
      scene.position(f.aircraft_id(), 1e-6 * static_cast<double>(f.time_us()), f.x_m(), f.y_m(), f.z_m());
      if (!subscribed(location_channel)) return;
      if (const auto fix = foxglove::location_fix(options.origin, f.aircraft_id(), f.x_m(), f.y_m(), f.z_m(), at_ns)) {
        publish(location_channel, *fix, at_ns);
      }
    } else if (topic.type == "updraft::msg::ThermalDetection") {
      msg::ThermalDetection d;
      if (dds::decode_cdr(s.cdr, d)) scene.verdict(d.aircraft_id(), d.verdict());
    } else if (topic.type == "updraft::msg::ThermalEstimate") {
      msg::ThermalEstimate e;
      if (dds::decode_cdr(s.cdr, e)) scene.estimate(e.aircraft_id(), e.method(), e.x_m(), e.y_m(), e.radius_m(), e.strength_m_s());
    } else if (topic.type == "updraft::msg::LiveThermalField") {
      msg::LiveThermalField t;
      if (!dds::decode_cdr(s.cdr, t)) return;
      std::vector<foxglove::ThermalTruth> field;
      const auto n = std::min({t.x_m().size(), t.y_m().size(), t.radius_m().size(), t.peak_m_s().size()});
      for (std::size_t i = 0; i < n; ++i) field.push_back({t.x_m()[i], t.y_m()[i], t.radius_m()[i], t.peak_m_s()[i]});
      scene.thermals(field, t.reference_height_m());
    }
  }

  void schedule_scene() {
    scene_timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(options.scene_period_s)));
    scene_timer.async_wait([this](const asio::error_code& ec) {
      if (ec || stopping) return;  // cancelled: stopping
      if (subscribed(scene_channel)) {
        const auto at = util::unix_time_ns();
        publish(scene_channel, scene.update(at), at);
      }
      schedule_scene();
    });
  }

  BridgeOptions options;
  asio::io_context io;
  Server server;
  asio::steady_timer scene_timer;
  int port = 0;
  std::string session_id = fmt::format("{:x}", util::unix_time_ns());
  std::map<Handle, Client, std::owner_less<Handle>> clients;
  std::map<std::uint32_t, foxglove::Channel> channels;
  std::map<std::string, std::uint32_t> channel_of_topic;
  std::uint32_t next_channel_id = 1;
  bool stopping = false;
  std::uint32_t location_channel = 0, scene_channel = 0;
  foxglove::Scene scene;
  BridgeCounts counts;  // socket thread; samples_dropped is the atomic below
  std::atomic<std::uint64_t> pending{0};
  std::atomic<std::uint64_t> samples_dropped{0};
  std::vector<std::unique_ptr<dds::RawReader>> readers;
  std::thread thread;
};

FoxgloveBridge::FoxgloveBridge(dds::Participant& participant, const BridgeOptions& options)
    : impl_(std::make_unique<Impl>(participant, options)) {}
FoxgloveBridge::~FoxgloveBridge() = default;

std::string FoxgloveBridge::url() const { return fmt::format("ws://{}:{}", impl_->options.bind, impl_->port); }

BridgeCounts FoxgloveBridge::counts() const {
  auto p = std::make_shared<std::promise<BridgeCounts>>();
  auto f = p->get_future();
  asio::post(impl_->io, [p, impl = impl_.get()] { p->set_value(impl->counts); });
  BridgeCounts c;
  if (f.wait_for(std::chrono::seconds(2)) == std::future_status::ready) c = f.get();
  c.samples_dropped = impl_->samples_dropped.load();
  return c;
}

int run_bridge(const BridgeOptions& options) {
  dds::StopSignal stop;
  const auto security = dds::security_for(options.security, "subscriber");
  dds::Participant participant(dds::resolve_domain_id(options.domain), dds::resolve_profiles_file(options.qos),
                               "updraft-bridge", security ? &*security : nullptr);
  FoxgloveBridge bridge(participant, options);
  spdlog::info("foxglove bridge of DDS domain {} at {} (open it in Foxglove: Open connection, Foxglove WebSocket)",
               participant.domain_id(), bridge.url());
  while (!stop.wait_for(std::chrono::milliseconds(500))) {
  }
  const auto c = bridge.counts();
  spdlog::info("foxglove bridge: served {} client(s), dropped {}, sent {} frames, {} samples dropped", c.clients_served,
               c.clients_dropped, c.frames_sent, c.samples_dropped);
  return 0;
}

namespace {

CommandRun add_bridge(CLI::App& app) {
  auto options = std::make_shared<BridgeOptions>();
  auto origin = std::make_shared<std::vector<double>>();
  auto* c = app.add_subcommand("bridge", "serve what a DDS domain carries to Foxglove (its WebSocket protocol)");
  c->add_option("--foxglove", options->port, "port of the Foxglove WebSocket server (0: any free port)")
      ->required()
      ->check(CLI::Range(0, 65535));
  c->add_option("--bind", options->bind, "address to listen on (localhost unless told otherwise)")->capture_default_str();
  c->add_option("--topics", options->topics,
                "topics to serve (default: all but the sweep's routed ones): " + dds::catalogue_names(false))
      ->delimiter(',');
  c->add_option("--origin", *origin,
                "LAT,LON in degrees: where x = y = 0 of the flight states is, for the map (default: the Olsztyn flight's start)")
      ->delimiter(',')
      ->expected(2);
  c->add_option("--client-backlog-bytes", options->max_client_backlog_bytes,
                "drop a client with more than this waiting to be sent to it")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{4096}, std::size_t{1} << 32));
  add_dds_options(*c, options->domain, options->qos);
  c->add_option("--security", options->security, "PKI folder: read as the subscriber role, under DDS-Security");
  return [options, origin] {
    if (!origin->empty()) {
      const double lat = (*origin)[0], lon = (*origin)[1];
      if (!(lat >= -89 && lat <= 89 && lon >= -180 && lon <= 180))
        throw InputError(fmt::format("bridge: --origin {},{} is out of range (latitude [-89, 89], longitude [-180, 180] "
                                     "degrees; a flat earth needs a latitude short of the poles)",
                                     lat, lon));
      options->origin.latitude_deg = lat;
      options->origin.longitude_deg = lon;
    }
    return run_bridge(*options);
  };
}

[[maybe_unused]] const bool kBridgeRegistered = register_command({70, "bridge", add_bridge});

}  // namespace

}  // namespace updraft::cli
