#pragma once
/// A stage's loop as pure code: what an atmosphere, glider or worker does with what reaches
/// it, with no DDS and no clock inside. Items that passed the wire checks go into its book
/// (each order once), the presence of the roles it watches is kept, the orders of a farm that
/// is lost leave the book, and the next ready item comes out. pipeline::Stage wires it to DDS;
/// the coordination simulator (tests/sim) drives the same class for its workers.

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <type_traits>
#include <utility>

#include "farm/presence.h"
#include "farm/worker_book.h"

namespace updraft::farm {

/// Defects a stage's loop can be made to have, so that a test shows the coordination
/// simulator catches each. Only tests set one (StageLoop::sabotage_for_tests).
enum class StageSabotage {
  kNone,
  kKeepLostFarmsOrders,  ///< a farm lost: its queued orders stay in the book
  kComputeDuplicates,    ///< an order that came twice is computed twice
};

template <class Book>
class StageLoop {
 public:
  using Item = std::decay_t<decltype(*std::declval<Book&>().next())>;

  /// A member lost this long is forgotten (a long-lived worker hears a farm for each sweep).
  static constexpr std::chrono::minutes kForgetLostAfter{10};

  explicit StageLoop(std::chrono::milliseconds forget_lost_after = kForgetLostAfter)
      : forget_lost_after_(forget_lost_after) {}

  /// An item that passed the wire checks: into the book, or counted as a duplicate.
  Intake admit(Item item) {
    ++admitted_;
    std::optional<Item> copy;
    if (sabotage_ == StageSabotage::kComputeDuplicates) copy = item;
    const Intake intake = book_.accept(std::move(item));
    if (intake == Intake::kDuplicate) {
      ++duplicates_;
      if (copy) again_.push_back(std::move(*copy));
    }
    return intake;
  }

  /// A watched peer's presence sample, or its liveliness back.
  void seen(const Member& member, Time now) { peers_.seen(member, now); }
  void alive(const Instance& instance, Time now) { peers_.alive(instance, now); }

  /// A watched peer's liveliness lost. When it is a farm, lost now: its orders leave the
  /// book (nobody would count them), and how many did is returned. So they do for an
  /// instance the book does not know (forgotten long ago, back by its liveliness alone and
  /// lost again before its next presence sample) when orders of it are held.
  std::optional<std::size_t> lost(const Instance& instance, Time now) {
    const Member* m = peers_.find(instance);
    const bool now_lost = peers_.lost(instance, now) == PresenceBook::Change::kLost;
    if (m && (!now_lost || m->role != Role::kFarm)) return std::nullopt;
    if (sabotage_ == StageSabotage::kKeepLostFarmsOrders) return 0;
    const std::size_t dropped = book_.forget_farm(instance);
    if (!m && dropped == 0) return std::nullopt;
    return dropped;
  }

  /// The next item ready to compute, taken out of the book.
  std::optional<Item> next() {
    if (!again_.empty()) {
      Item item = std::move(again_.front());
      again_.pop_front();
      return item;
    }
    return book_.next();
  }

  /// Between items: forgets peers lost long ago.
  void tick(Time now) { peers_.forget_lost(now, forget_lost_after_); }

  const Book& book() const { return book_; }
  const PresenceBook& peers() const { return peers_; }
  std::uint64_t admitted() const { return admitted_; }
  std::uint64_t duplicates() const { return duplicates_; }

  void sabotage_for_tests(StageSabotage s) { sabotage_ = s; }

 private:
  std::chrono::milliseconds forget_lost_after_;
  Book book_;
  PresenceBook peers_;  ///< of the watched roles
  std::uint64_t admitted_ = 0;
  std::uint64_t duplicates_ = 0;
  StageSabotage sabotage_ = StageSabotage::kNone;
  std::deque<Item> again_;  ///< only under StageSabotage::kComputeDuplicates
};

}  // namespace updraft::farm
