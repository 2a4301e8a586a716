#pragma once
/// The renewal watchdog's decisions (dds::with_participant_renewal, service.h): after each of
/// its 250-ms waits it looks at the participant and says whether to start again with a new
/// one, for a freeze past the lease, a Discovery Server lost and found again by a probe
/// participant, or a secure handshake that hangs; at most `max_per_minute` times a minute.
/// A template of the participant so that its rules are tested without DDS (`P` has
/// secure(), stalled_peer(bound), server_lost_for(bound) and has_server(), as
/// dds::Participant has).

#include <spdlog/spdlog.h>

#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "util/wedge_guard.h"

namespace updraft::dds {

/// The handshake watchdog of a secure process: how long a secure peer's handshake may stay
/// unfinished, with no other one ending, before the process makes itself a new participant
/// (dds/handshake_watch.h, which adds a fifth per secure peer known; and it doubles with
/// each renewal in the last minute), and how many new participants it may make. The bound
/// is UPDRAFT_HANDSHAKE_TIMEOUT_S (default 1.5 s, so 2.7 s with 4 peers: a handshake ends
/// after 0, 1 or 2 of Fast DDS's 1-s resends here, or never; a stalled one costs the start
/// its bound and a new handshake, and the quick preset's secure start must stay within 5 s of
/// its plain one).
struct RenewalPolicy {
  std::chrono::milliseconds handshake_bound{1500};
  /// A Discovery Server lost this long and not back: a new participant looks for one, and
  /// replaces the old one once it has found one (dds/server_watch.h).
  std::chrono::milliseconds server_bound{5000};
  /// The process was frozen (SIGSTOP, a debugger, a paused VM) longer than this: past its
  /// participant's lease (10 s, deploy/dds/profiles.xml) every peer has dropped it, and
  /// Fast DDS 2.9.1 does not always match its endpoints again (found by the chaos soak: a
  /// glider stopped 17.8 s was "alive again" to the farm, but no order it was given ever
  /// came back), so it starts again with a new participant.
  std::chrono::milliseconds frozen_bound{10000};  ///< $UPDRAFT_FROZEN_BOUND_S overrides
  unsigned max_per_minute = 6;
  std::vector<int> kept_descriptors;  ///< kept open should a hung renewal restart the program
  static RenewalPolicy from_environment();
};

/// A renewal's deletion and creation take 0.02 ... 1.2 s: past this, Fast DDS is wedged (the
/// guard's message says 30 s).
constexpr std::chrono::seconds kRenewalBound{30};

/// The watchdog of one participant's life.
template <class P>
class RenewalWatch {
 public:
  using Clock = std::chrono::steady_clock;

  /// `renewals`: when the last renewals were asked for, kept across lives (the budget).
  /// `probe`: where a client looking for a server is made (by `make`), to take over.
  /// `renew`: asks the body to stop so that it starts again with a new participant.
  RenewalWatch(const RenewalPolicy& policy, std::deque<Clock::time_point>& renewals, P& participant,
               std::unique_ptr<P>& probe, std::function<std::unique_ptr<P>()> make, std::function<void()> renew,
               std::function<void()> on_wedged)
      : policy_(policy), renewals_(renewals), participant_(participant), probe_(probe), make_(std::move(make)),
        renew_(std::move(renew)), on_wedged_(std::move(on_wedged)) {}

  /// One look, `frozen` being how long the last wait took; false once a renewal is asked for
  /// (this life is over). A rule that has spent the budget lets this participant go on, and
  /// the others still watch it: a process that gave up on a hung handshake is renewed all the
  /// same when it is frozen past its lease, or loses its server, with the budget back; and
  /// 10 minutes on, a handshake that hangs is renewed for again.
  bool look(Clock::time_point now, Clock::duration frozen) {
    // A 250-ms wait that took longer than a lease: this process was frozen. (The wait
    // alone: making a probe participant below may take seconds.)
    if (frozen > policy_.frozen_bound) {
      if (!budget_left(now)) {
        spdlog::warn("this process was frozen for {:.1f} s, past its participant's lease; {} new participants in "
                     "the last minute already, so going on with this one",
                     std::chrono::duration<double>(frozen).count(), renewals_.size());
        return true;
      }
      spdlog::warn("this process was frozen for {:.1f} s, past its participant's lease: every peer has dropped it "
                   "(Fast DDS 2.9.1 does not always match it again): starting again with a new participant",
                   std::chrono::duration<double>(frozen).count());
      if (probe_) {  // frozen as long: no better than the old one
        util::WedgeGuard guard(kRenewalBound, on_wedged_);
        probe_.reset();
      }
      return renew_now(now);
    }
    // A client that lost its server: a new participant looks for one, and takes over
    // once it has found one (dds/server_watch.h). Till then the old one goes on. (Once
    // lost, the old one is not trusted again: that it hears a server's announcement
    // does not mean it is registered with it.)
    if (!probe_) {
      if (const auto lost = participant_.server_lost_for(policy_.server_bound)) {
        if (!budget_left(now)) return true;  // it goes on with this one meanwhile
        spdlog::warn("the Discovery Server has been lost for {:.1f} s (Fast DDS 2.9.1 never registers with it "
                     "again): looking for one with a new participant",
                     1e-3 * static_cast<double>(lost->count()));
        try {
          util::WedgeGuard guard(kRenewalBound, on_wedged_);
          probe_ = make_();
        } catch (const std::exception& e) {
          // The main thread tries once more, after deleting the old one.
          spdlog::error("cannot make a new participant beside the old one ({}): starting again", e.what());
          return renew_now(now);
        }
      }
    } else if (probe_->has_server()) {
      spdlog::warn("the new participant has found a Discovery Server: starting again with it");
      return renew_now(now);
    }
    if (!participant_.secure()) return true;
    if (handshakes_given_up_at_) {
      if (now - *handshakes_given_up_at_ < kHandshakeRearm) return true;
      handshakes_given_up_at_.reset();  // a hang of later on is a new one
    }
    // Twice as patient after each renewal of the last minute: one that did not help
    // was more likely load than a hung pair.
    const bool left = budget_left(now);
    const auto stall = participant_.stalled_peer(policy_.handshake_bound * (1u << std::min<std::size_t>(renewals_.size(), 8)));
    if (!stall) return true;
    if (!left) {
      // For the next 10 minutes of this participant: renewals that did not help a minute ago
      // would not now.
      spdlog::warn("the DDS-Security handshake with participant {} has not finished, nor any other of ours, for "
                   "{:.1f} s; {} new participants in the last minute already, so going on with this one (still "
                   "watched for freezes and a lost server)",
                   stall->peer, 1e-3 * static_cast<double>(stall->waited.count()), renewals_.size());
      handshakes_given_up_at_ = now;
      return true;
    }
    spdlog::warn("the DDS-Security handshake with participant {} has not finished, nor any other of ours, for "
                 "{:.1f} s (Fast DDS 2.9.1 leaves some pairs hanging): starting again with a new participant",
                 stall->peer, 1e-3 * static_cast<double>(stall->waited.count()));
    return renew_now(now);
  }

 private:
  bool budget_left(Clock::time_point now) {
    while (!renewals_.empty() && now - renewals_.front() > std::chrono::minutes(1)) renewals_.pop_front();
    return renewals_.size() < policy_.max_per_minute;
  }
  bool renew_now(Clock::time_point now) {
    renewals_.push_back(now);
    renew_();
    return false;
  }

  const RenewalPolicy& policy_;
  std::deque<Clock::time_point>& renewals_;
  P& participant_;
  std::unique_ptr<P>& probe_;
  std::function<std::unique_ptr<P>()> make_;
  std::function<void()> renew_;
  std::function<void()> on_wedged_;
  std::optional<Clock::time_point> handshakes_given_up_at_;
  /// How long a hung handshake given up on is let be: then it is watched for again.
  static constexpr std::chrono::minutes kHandshakeRearm{10};
};

}  // namespace updraft::dds
