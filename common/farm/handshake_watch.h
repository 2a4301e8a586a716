#pragma once
/// Secure peers whose DDS-Security handshake never ends. Under Fast DDS 2.9.1 a pair of
/// participants now and then never completes its authentication handshake (a handshake
/// message that arrives while another thread holds the remote's state is dropped, and a
/// first request that could not be sent is never retried; README "Security"): both stay up
/// and never match. A peer is "discovered" when its participant announcement arrives
/// (before authentication starts) and "settled" when the handshake ends either way
/// (authorised, or refused: another PKI's certificate, say). A secure peer discovered and not
/// settled within a bound is stalled; the process then recovers by making a new participant
/// (a new GUID: fresh handshakes with everyone). Pure bookkeeping: the caller passes time.

#include <chrono>
#include <map>
#include <optional>
#include <string>

namespace updraft::farm {

class HandshakeWatch {
 public:
  using Clock = std::chrono::steady_clock;

  /// A participant announcement arrived. `secure`: it carries an identity token (a plain
  /// participant, which no secure one will ever authenticate, is not waited for).
  void discovered(const std::string& peer, bool secure, Clock::time_point now);
  /// Its handshake ended (authorised or not).
  void settled(const std::string& peer);
  /// It left (or its lease ran out): nothing to wait for.
  void removed(const std::string& peer);

  /// The longest-waiting secure peer discovered more than `bound` ago and not settled.
  std::optional<std::string> stalled(Clock::time_point now, std::chrono::milliseconds bound) const;
  /// Secure peers discovered and not settled yet.
  std::size_t pending() const { return pending_.size(); }
  std::size_t settled_count() const { return settled_.size(); }

 private:
  std::map<std::string, Clock::time_point> pending_;  ///< peer -> when discovered
  std::map<std::string, bool> settled_;               ///< peers whose handshake ended
};

}  // namespace updraft::farm
