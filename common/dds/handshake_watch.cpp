#include "dds/handshake_watch.h"

#include <algorithm>

namespace updraft::dds {

void HandshakeWatch::discovered(const std::string& peer, bool secure, Clock::time_point now, const std::string& process) {
  if (!process.empty() && !process_.count(peer)) {
    // The same process under a new participant: its old one is gone.
    for (auto it = process_.begin(); it != process_.end();) {
      if (it->second == process) {
        pending_.erase(it->first);
        settled_.erase(it->first);
        it = process_.erase(it);
      } else {
        ++it;
      }
    }
    process_[peer] = process;
  }
  // A settled peer announcing itself again (every second) is not a new handshake.
  if (!secure || settled_.count(peer)) return;
  pending_.emplace(peer, now);
}

void HandshakeWatch::settled(const std::string& peer, Clock::time_point now, bool authorised) {
  pending_.erase(peer);
  settled_[peer] = true;
  if (authorised) progress_ = progress_ ? std::max(*progress_, now) : now;
}

void HandshakeWatch::removed(const std::string& peer) {
  pending_.erase(peer);
  settled_.erase(peer);
  process_.erase(peer);
}

std::optional<HandshakeWatch::Stall> HandshakeWatch::stalled(Clock::time_point now,
                                                             std::chrono::milliseconds bound) const {
  std::optional<Stall> oldest;
  Clock::time_point since{};
  for (const auto& [peer, discovered_at] : pending_) {
    const auto at = progress_ ? std::max(discovered_at, *progress_) : discovered_at;
    // A fifth more per secure peer known (each is a handshake to do, and a renewal costs every
    // peer one more); the lower id of the pair renews first, the other end a quarter later.
    const auto known = static_cast<long>(pending_.size() + settled_.size());
    const auto grown = bound + bound * known / 5;
    const auto wait = peer < self_ ? grown + grown / 4 : grown;
    if (now - at > wait && (!oldest || at < since)) {
      oldest = Stall{peer, std::chrono::duration_cast<std::chrono::milliseconds>(now - at)};
      since = at;
    }
  }
  return oldest;
}

}  // namespace updraft::dds
