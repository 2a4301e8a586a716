#include "farm/handshake_watch.h"

namespace updraft::farm {

void HandshakeWatch::discovered(const std::string& peer, bool secure, Clock::time_point now) {
  // A settled peer announcing itself again (every second) is not a new handshake.
  if (!secure || settled_.count(peer)) return;
  pending_.emplace(peer, now);
}

void HandshakeWatch::settled(const std::string& peer) {
  pending_.erase(peer);
  settled_[peer] = true;
}

void HandshakeWatch::removed(const std::string& peer) {
  pending_.erase(peer);
  settled_.erase(peer);
}

std::optional<std::string> HandshakeWatch::stalled(Clock::time_point now, std::chrono::milliseconds bound) const {
  std::optional<std::string> oldest;
  Clock::time_point since{};
  for (const auto& [peer, at] : pending_) {
    if (now - at > bound && (!oldest || at < since)) {
      oldest = peer;
      since = at;
    }
  }
  return oldest;
}

}  // namespace updraft::farm
