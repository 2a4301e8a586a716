#pragma once
/// Presence on "updraft/presence": every service announces who it is (role, name, instance,
/// host) and keeps its writer's liveliness up from the loop that does its work, so a process
/// that dies, hangs or is paused is reported lost once its lease runs out. The watch side
/// turns samples and liveliness changes into member events keyed by instance.
///
/// A presence writer is in two partitions: the default one, where the farm and every tool
/// (echo, the web view, a foreign subscriber) read all of them, and its role's
/// ("presence.worker"), where a watch that needs only some roles reads them. Every secure
/// pair that matches costs a key exchange and a heartbeat at each liveliness assertion: with
/// 27 workers that read every presence, 30 processes made 812 matched pairs, where reading
/// the farm's, the atmosphere's and the glider's makes it 110.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "dds/pubsub.h"
#include "farm/presence.h"

namespace updraft::dds {

/// The partition of a role's presence writers, besides the default one.
std::string presence_partition(farm::Role role);

class Presence {
 public:
  Presence(Participant& participant, farm::Role role, const std::string& name, const std::string& sweep_id,
           unsigned lanes = 1);
  /// Call from the work loop (MANUAL_BY_TOPIC liveliness): a hung loop is a dead process.
  /// Every few seconds it also writes the status again, so that a reader that missed the
  /// first one (its match came late, or the sample was lost) still learns who this is.
  /// Asserts at most once per the profile's announcement period (0.3 s against a 1.5 s
  /// lease): each assertion is a heartbeat to every matched reader (the farm, the workers and
  /// the tools read presence), so loops that call this every 100 ms cost a mesh of 30 secure
  /// processes thousands of encrypted messages a second.
  void assert_alive();
  const farm::Member& self() const { return self_; }
  /// Readers of this presence matched now.
  int matched() const { return writer_->matched(); }

 private:
  farm::Member self_;
  sweep::ServiceStatus status_;
  std::chrono::steady_clock::time_point announced_;
  std::chrono::steady_clock::time_point asserted_{};
  /// In both partitions, or, where the identity's permissions predate the role partitions,
  /// in the default one only (with a warning).
  static std::unique_ptr<Writer<sweep::ServiceStatus>> make_writer(Participant& participant, farm::Role role);
  std::unique_ptr<Writer<sweep::ServiceStatus>> writer_;
  std::chrono::nanoseconds assert_every_;
};

/// A presence asserted from its owner's loop and, while the owner is busy with one long
/// step it cannot break up (a worker's training of an order, the farm's aggregation of an alpha:
/// seconds each under a sanitizer or with many runs), from a thread of its own every
/// `period`, so that a busy process is not taken for a lost one. A stopped process
/// (SIGSTOP) stops that thread too. Every assertion goes through it.
class KeptAlive {
 public:
  KeptAlive(Participant& participant, farm::Role role, const std::string& name, const std::string& sweep_id,
            unsigned lanes = 1, std::chrono::milliseconds period = std::chrono::milliseconds(250));
  ~KeptAlive();
  KeptAlive(const KeptAlive&) = delete;
  KeptAlive& operator=(const KeptAlive&) = delete;

  /// From the loop (Presence::assert_alive).
  void assert_alive();
  /// Runs `step()` with liveliness asserted meanwhile; returns what it returns.
  template <class Step>
  auto busy(Step&& step) {
    struct Busy {
      std::atomic<bool>& flag;
      explicit Busy(std::atomic<bool>& f) : flag(f) { flag.store(true); }
      ~Busy() { flag.store(false); }
    } busy(busy_);
    return step();
  }
  const farm::Member& self() const { return presence_.self(); }

 private:
  Presence presence_;
  std::mutex mutex_;  ///< the loop and the thread both assert
  std::atomic<bool> busy_{false};
  std::mutex quit_mutex_;
  std::condition_variable quit_cv_;
  bool quit_ = false;
  std::thread thread_;  // last: started once the rest is made, joined first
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
  /// whose instance is not its writer's is refused through `drops`. `roles`: the roles to
  /// watch (their partitions), every role when empty.
  PresenceWatch(Participant& participant, std::string sweep_id, DropLog& drops,
                std::function<void(const PresenceEvent&)> on_event, const std::vector<farm::Role>& roles = {});

 private:
  std::string sweep_id_;
  DropLog& drops_;
  std::function<void(const PresenceEvent&)> on_event_;
  std::unique_ptr<Reader<sweep::ServiceStatus>> make_reader(Participant& participant,
                                                            const std::vector<std::string>& partitions);
  /// In the roles' partitions, or, where the identity's permissions predate them, in the
  /// default one (every role's presence, with a warning).
  std::unique_ptr<Reader<sweep::ServiceStatus>> reader_;
};

}  // namespace updraft::dds
