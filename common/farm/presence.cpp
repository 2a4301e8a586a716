#include "farm/presence.h"

#include <fmt/format.h>

#include <algorithm>

namespace updraft::farm {

const char* role_name(Role role) {
  switch (role) {
    case Role::kFarm: return "farm";
    case Role::kAtmosphere: return "atmosphere";
    case Role::kGlider: return "glider";
    case Role::kWorker: return "worker";
    case Role::kDetector: return "detector";
  }
  return "unknown";
}

std::optional<Role> role_of(std::uint8_t value) {
  if (value >= kRoleCount) return std::nullopt;
  return static_cast<Role>(value);
}

std::string describe(const Member& m) {
  return fmt::format("{} {} (instance {})", role_name(m.role), m.name, m.instance);
}

PresenceBook::Change PresenceBook::seen(const Member& m, Time now) {
  auto it = members_.find(m.instance);
  if (it == members_.end()) {
    members_.emplace(m.instance, Entry{m, true, next_order_++});
    absent_since_[static_cast<std::size_t>(m.role)].reset();
    return Change::kJoined;
  }
  it->second.member = m;
  return alive(m.instance, now);
}

PresenceBook::Change PresenceBook::alive(const Instance& instance, Time) {
  auto it = members_.find(instance);
  if (it == members_.end() || it->second.alive) return Change::kNone;
  it->second.alive = true;
  absent_since_[static_cast<std::size_t>(it->second.member.role)].reset();
  return Change::kBack;
}

PresenceBook::Change PresenceBook::lost(const Instance& instance, Time now) {
  auto it = members_.find(instance);
  if (it == members_.end() || !it->second.alive) return Change::kNone;
  it->second.alive = false;
  it->second.lost_at = now;
  const Role role = it->second.member.role;
  if (alive_count(role) == 0) absent_since_[static_cast<std::size_t>(role)] = now;
  return Change::kLost;
}

const Member* PresenceBook::find(const Instance& instance) const {
  auto it = members_.find(instance);
  return it == members_.end() ? nullptr : &it->second.member;
}

bool PresenceBook::is_alive(const Instance& instance) const {
  auto it = members_.find(instance);
  return it != members_.end() && it->second.alive;
}

std::vector<const Member*> PresenceBook::alive_of(Role role) const {
  std::vector<const Entry*> entries;
  for (const auto& [id, e] : members_) {
    if (e.alive && e.member.role == role) entries.push_back(&e);
  }
  std::sort(entries.begin(), entries.end(), [](const Entry* a, const Entry* b) { return a->order < b->order; });
  std::vector<const Member*> out;
  for (const Entry* e : entries) out.push_back(&e->member);
  return out;
}

std::size_t PresenceBook::alive_count(Role role) const {
  return static_cast<std::size_t>(std::count_if(members_.begin(), members_.end(), [&](const auto& kv) {
    return kv.second.alive && kv.second.member.role == role;
  }));
}

std::vector<Instance> PresenceBook::forget_lost(Time now, std::chrono::milliseconds after) {
  std::vector<Instance> out;
  for (auto it = members_.begin(); it != members_.end();) {
    if (!it->second.alive && now - it->second.lost_at > after) {
      out.push_back(it->first);
      it = members_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

std::optional<Time> PresenceBook::absent_since(Role role) const { return absent_since_[static_cast<std::size_t>(role)]; }

}  // namespace updraft::farm
