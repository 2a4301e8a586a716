#pragma once
/// Secure peers whose DDS-Security handshake never ends. Under Fast DDS 2.9.1 a pair of
/// participants now and then never completes its authentication handshake (a handshake
/// message that arrives while another thread holds the remote's state is dropped, and a
/// first request that could not be sent is never retried; README "Security"): both stay up
/// and never match. A peer is "discovered" when its participant announcement arrives
/// (before authentication starts) and "settled" when the handshake ends either way
/// (authorised, or refused: another PKI's certificate, say).
///
/// A handshake that is slow is not a stalled one. Fast DDS runs a participant's handshakes
/// one after another on its own threads, and each costs signatures and a key agreement: 30
/// secure participants started at once on 2 cores have 435 pairs to settle, which takes tens
/// of seconds, and a fixed bound counted from discovery called most of them stalled (each
/// renewal then gave every peer one more handshake to do: 210 renewals in one start). So a
/// pending peer's wait counts from the later of its discovery and this participant's last
/// settled handshake: a peer is stalled when the bound passed with no handshake of this
/// participant ending at all.
///
/// The bound grows by a fifth for every secure peer known, pending or settled: at 30
/// participants a bound of 3 s (4 s at 5) renewed 100 to 200 participants in one start, each
/// renewal giving every peer one more handshake to do, where 10 s renewed none. At 5 it is
/// 2.7 s from a base of 1.5 s: Fast DDS resends a handshake message every second, and at 5
/// processes a handshake ended after 0, 1 or 2 resends (gaps of 0.02, 0.95 and 1.96 s
/// between settled handshakes, 25 starts), or never. Both ends of a hanging pair
/// see it: the end with the lower instance id renews first (at the bound); the other waits
/// a quarter as long again, time enough for the first end's new participant to be discovered and
/// supersede the old one (below), so that one renewal mends the pair, yet a pair that only
/// one end sees hanging is still mended. The caller then makes a new participant
/// (a new GUID: fresh handshakes with everyone). Pure bookkeeping: the caller passes time.
///
/// A peer that renewed leaves its old participant behind, and Fast DDS 2.9.1 tells nobody
/// whose handshake with it had not ended that it is gone: each of them saw a stalled
/// handshake with a dead participant and renewed in turn (one renewal made 20 more at 30
/// participants). So every updraft participant announces its process ("host/pid", a
/// propagated property), and a peer discovered from the same process as an earlier one
/// supersedes it: the old one is no longer waited for.

#include <chrono>
#include <map>
#include <optional>
#include <string>

namespace updraft::dds {

class HandshakeWatch {
 public:
  using Clock = std::chrono::steady_clock;
  struct Stall {
    std::string peer;
    std::chrono::milliseconds waited;  ///< since its wait started (see above)
  };

  /// A participant announcement arrived. `secure`: it carries an identity token (a plain
  /// participant, which no secure one will ever authenticate, is not waited for).
  /// `process`: the peer's process key ("" when it announced none: a foreign participant).
  void discovered(const std::string& peer, bool secure, Clock::time_point now, const std::string& process = "");
  /// This participant's own instance id (the tie-break between the two ends of a pair).
  void set_self(std::string self) { self_ = std::move(self); }
  /// Its handshake ended (authorised or not). Only an authorised one is progress: a refused
  /// peer is validated again at each of its announcements.
  void settled(const std::string& peer, Clock::time_point now, bool authorised = true);
  /// It left (or its lease ran out): nothing to wait for.
  void removed(const std::string& peer);

  /// The longest-waiting secure peer not settled, whose wait (from the later of its
  /// discovery and the last settled handshake) passed `bound` plus a fifth of it per secure
  /// peer known, or 1.25 times that where the peer's instance id is the lower one of the pair.
  std::optional<Stall> stalled(Clock::time_point now, std::chrono::milliseconds bound) const;
  /// Secure peers discovered and not settled yet.
  std::size_t pending() const { return pending_.size(); }
  std::size_t settled_count() const { return settled_.size(); }

 private:
  std::map<std::string, Clock::time_point> pending_;  ///< peer -> when discovered
  std::map<std::string, bool> settled_;               ///< peers whose handshake ended
  std::map<std::string, std::string> process_;        ///< peer -> its process key
  std::optional<Clock::time_point> progress_;         ///< when a handshake last ended
  std::string self_;
};

}  // namespace updraft::dds
