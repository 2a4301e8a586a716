#pragma once
/// A Fast DDS Discovery Server this participant had and lost. Under Fast DDS 2.9.1 a client
/// whose server's lease ran out (the server gone longer than its lease, or this process
/// stopped that long: SIGSTOP, a debugger, a frozen VM) never registers with it again, even
/// once the server is back: it discovers no new peer, and peers that dropped it meanwhile
/// (their lease of it ran out too) never see it again. Found by a glider stopped for 22 s
/// mid-sweep: on waking it dropped the server at once and was never seen again by the farm.
/// A new participant does register (a client announces itself to its servers until one
/// answers), so a server lost and not back within a bound is the caller's cue to make one,
/// and to take it instead of the old one once it has found a server: until then the old
/// participant's matches, made before, still carry the data between the peers it knows.
/// Pure bookkeeping: the caller passes time.

#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <string>

namespace updraft::dds {

class ServerWatch {
 public:
  using Clock = std::chrono::steady_clock;

  /// `servers`: the instance ids (GUID prefixes, 24 hex digits) of the servers of a
  /// participant's own configuration, besides the prefixes Fast DDS gives the servers of
  /// ROS_DISCOVERY_SERVER and `fast-discovery-server -i N` ("DS", N, "_EPROSIMA").
  explicit ServerWatch(std::set<std::string> servers = {}) : servers_(std::move(servers)) {}

  static bool is_default_server_prefix(const std::string& peer);
  bool is_server(const std::string& peer) const { return servers_.count(peer) || is_default_server_prefix(peer); }

  /// A peer's participant announcement arrived, or it left or its lease ran out (others
  /// are ignored).
  void discovered(const std::string& peer);
  void removed(const std::string& peer, Clock::time_point now);

  /// How long since the last server known was lost, when no server is known now and that
  /// was more than `bound` ago; nothing for a participant that never had a server.
  std::optional<std::chrono::milliseconds> lost_for(Clock::time_point now, std::chrono::milliseconds bound) const;
  /// A server is known now.
  bool known() const { return !known_.empty(); }

 private:
  std::set<std::string> servers_;
  std::set<std::string> known_;
  std::optional<Clock::time_point> lost_at_;
};

}  // namespace updraft::dds
