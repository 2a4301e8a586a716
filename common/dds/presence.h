#pragma once
/// Presence on "updraft/presence": every service announces who it is (role, name, instance,
/// host) and keeps its writer's liveliness up from the loop that does its work, so a process
/// that dies, hangs or is paused is reported lost once its lease runs out. The watch side
/// turns samples and liveliness changes into member events keyed by instance.

#include <chrono>
#include <functional>
#include <string>

#include "dds/pubsub.h"
#include "farm/presence.h"

namespace updraft::dds {

class Presence {
 public:
  Presence(Participant& participant, farm::Role role, const std::string& name, const std::string& sweep_id,
           unsigned lanes = 1);
  /// Call from the work loop (MANUAL_BY_TOPIC liveliness): a hung loop is a dead process.
  /// Every few seconds it also writes the status again, so that a reader that missed the
  /// first one (its match came late, or the sample was lost) still learns who this is.
  void assert_alive();
  const farm::Member& self() const { return self_; }

 private:
  farm::Member self_;
  sweep::ServiceStatus status_;
  std::chrono::steady_clock::time_point announced_;
  Writer<sweep::ServiceStatus> writer_;
};

/// A member event from the presence topic. kSeen carries the whole member; kAlive and kLost
/// only its instance.
struct PresenceEvent {
  enum class Kind { kSeen, kAlive, kLost };
  Kind kind = Kind::kSeen;
  farm::Member member;
};

class PresenceWatch {
 public:
  /// `on_event` runs on a DDS listener thread. Members of other sweeps are ignored; a sample
  /// whose instance is not its writer's is refused through `drops`.
  PresenceWatch(Participant& participant, std::string sweep_id, DropLog& drops,
                std::function<void(const PresenceEvent&)> on_event);

 private:
  std::string sweep_id_;
  DropLog& drops_;
  std::function<void(const PresenceEvent&)> on_event_;
  Reader<sweep::ServiceStatus> reader_;
};

}  // namespace updraft::dds
