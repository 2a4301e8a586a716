#include "dds/server_watch.h"

namespace updraft::dds {

bool ServerWatch::is_default_server_prefix(const std::string& peer) {
  // 44.53.NN.5f.45.50.52.4f.53.49.4d.41: "DS", the server's id, "_EPROSIMA"
  return peer.size() == 24 && peer.compare(0, 4, "4453") == 0 && peer.compare(6, 18, "5f4550524f53494d41") == 0;
}

void ServerWatch::discovered(const std::string& peer) {
  if (!is_server(peer)) return;
  known_.insert(peer);
  lost_at_.reset();
}

void ServerWatch::removed(const std::string& peer, Clock::time_point now) {
  if (known_.erase(peer) == 0) return;
  if (known_.empty()) lost_at_ = now;
}

std::optional<std::chrono::milliseconds> ServerWatch::lost_for(Clock::time_point now, std::chrono::milliseconds bound) const {
  if (!lost_at_ || !known_.empty() || now - *lost_at_ <= bound) return std::nullopt;
  return std::chrono::duration_cast<std::chrono::milliseconds>(now - *lost_at_);
}

}  // namespace updraft::dds
