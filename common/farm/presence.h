#pragma once
/// Who is on the domain: the members of a sweep as their presence samples and liveliness
/// tell it. A member is a process instance (its participant's GUID prefix), not a name: a
/// process restarted under the same name is a new member, and the old one's lease running
/// out never touches it. Pure bookkeeping: events in, answers out; the caller passes time.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace updraft::farm {

using Clock = std::chrono::steady_clock;
using Time = Clock::time_point;
/// A process incarnation: its DDS participant's GUID prefix, as 24 hex digits.
using Instance = std::string;

/// Numeric values match updraft::sweep::ROLE_* in idl/sweep.idl.
enum class Role : std::uint8_t { kFarm = 0, kAtmosphere = 1, kGlider = 2, kWorker = 3, kDetector = 4 };
constexpr std::size_t kRoleCount = 5;

/// "farm", "atmosphere", "glider", "worker", "detector".
const char* role_name(Role role);
/// The role of a wire value, or nullopt when it is none.
std::optional<Role> role_of(std::uint8_t value);

struct Member {
  Role role = Role::kWorker;
  std::string name;  ///< operator-given, reusable
  Instance instance;
  std::string host;
  std::uint32_t pid = 0;
  unsigned lanes = 1;  ///< worker: runs trained together
};

/// "worker w1 (instance 010f…)" for logs, with the whole instance: its first digits are the
/// vendor's and the host's, the same for every process of a host.
std::string describe(const Member& m);

class PresenceBook {
 public:
  enum class Change { kNone, kJoined, kBack, kLost };

  /// A presence sample: joined when new, back when it was lost.
  Change seen(const Member& m, Time now);
  /// Its liveliness came back (or a writer re-matched).
  Change alive(const Instance& instance, Time now);
  /// Its liveliness was lost (lease ran out, or its writer went away).
  Change lost(const Instance& instance, Time now);

  const Member* find(const Instance& instance) const;
  bool is_alive(const Instance& instance) const;
  /// Alive members of `role`, in the order they first joined.
  std::vector<const Member*> alive_of(Role role) const;
  std::size_t alive_count(Role role) const;
  /// When the last member of `role` stopped being alive; nullopt while one is alive or
  /// none ever was (then `first_seen` of the book is the reference).
  std::optional<Time> absent_since(Role role) const;

  /// Forgets the members lost for longer than `after` (so that a book of a long sweep with
  /// restarts does not grow without end) and returns them. A forgotten instance that
  /// speaks again is a stranger: its presence sample makes it a new member.
  std::vector<Instance> forget_lost(Time now, std::chrono::milliseconds after);
  std::size_t size() const { return members_.size(); }

 private:
  struct Entry {
    Member member;
    bool alive = true;
    std::uint64_t order = 0;  ///< join order
    Time lost_at{};           ///< when it was last lost
  };
  std::map<Instance, Entry> members_;
  std::uint64_t next_order_ = 0;
  std::optional<Time> absent_since_[kRoleCount];
};

}  // namespace updraft::farm
