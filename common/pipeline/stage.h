#pragma once
/// The one shell of the sweep's pipeline stages: admit -> hold -> compute -> push. A stage
/// reads the samples routed into its own partition ("<role>.<instance>") and admits those
/// that pass the wire checks and are addressed to this instance (the rest are dropped and
/// counted, see DropLog). It holds what it admitted in a book until it is ready (what it
/// admits, holds, drops for a lost farm and takes next is farm::StageLoop, pure code that the
/// coordination simulator drives too; this shell wires it to DDS and the clock), computes
/// each ready item's output with a pure model function (experiment/, through pipeline/wire.h's
/// packing), and writes the output into the partition of the instance that comes next in
/// the item's route.
///
/// The three stages are this template with their own spec (pipeline/stages.h):
/// - the atmosphere: work order -> air, held in arrival order;
/// - the glider: air -> flight states, held in arrival order;
/// - the worker: flight states -> run results for the farm. Its book is a farm::WorkerBook,
///   which holds an order until its control sets are in and drops the orders of a farm that
///   is lost, and its compute is broken into lane groups, between which a stop is honoured.
///
/// Presence is asserted from the serving loop, so a stage that hangs is reported lost; and
/// from a thread of its own while a compute step that cannot be broken up runs
/// (StageSteps::busy).

#include <malloc.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "farm/stage_loop.h"
#include "farm/worker_book.h"
#include "pipeline/service.h"
#include "pipeline/wire.h"
#include "util/idle_trim.h"

namespace updraft::pipeline {

using dds::DropLog;
using dds::Inbox;
using dds::KeptAlive;
using dds::partition_of;
using dds::PresenceEvent;
using dds::PresenceWatch;
using dds::Reader;
using dds::Refusal;
using dds::RoutedWriter;
using dds::sender_instance;
using dds::StopSignal;

/// What a stage admitted, held in arrival order: the atmosphere's and the glider's book.
/// farm::WorkerBook has the same calls.
template <class Item>
class ArrivalOrder {
 public:
  farm::Intake accept(Item item) {
    items_.push_back(std::move(item));
    return farm::Intake::kQueued;
  }
  std::optional<Item> next() {
    if (items_.empty()) return std::nullopt;
    Item item = std::move(items_.front());
    items_.pop_front();
    return item;
  }
  /// Nothing waits in arrival order.
  std::size_t waiting() const { return 0; }
  std::size_t forget_farm(const farm::Instance& farm) {
    const auto before = items_.size();
    items_.erase(std::remove_if(items_.begin(), items_.end(), [&](const Item& i) { return i.route().farm() == farm; }),
                 items_.end());
    return before - items_.size();
  }

 private:
  std::deque<Item> items_;
};

/// What a compute may do between the steps of one long item: see whether a stop was asked
/// for, and run a step that cannot be broken up with presence kept alive meanwhile.
class StageSteps {
 public:
  StageSteps(StopSignal& stop, KeptAlive& presence) : stop_(stop), presence_(presence) {}
  bool stop_requested() const { return stop_.stop_requested(); }
  void busy(const std::function<void()>& step) {
    presence_.busy([&] { step(); });
  }

 private:
  StopSignal& stop_;
  KeptAlive& presence_;
};

/// What tells one stage from another. `Book` holds the admitted items (its item type is what
/// `next()` returns); the default holds the samples themselves, in arrival order.
template <class In, class Out, class Book = ArrivalOrder<In>>
struct StageSpec {
  using Item = typename std::decay_t<decltype(*std::declval<Book&>().next())>;

  farm::Role role = farm::Role::kWorker;
  const char* input_what = "";  ///< for the drop log: "a work order"
  const char* next_role = "";   ///< the receivers' partition prefix: "glider"
  /// This stage's instance in a sample's route.
  std::function<const std::string&(const sweep::OrderRoute&)> self;
  /// The receiving instance of an item's output.
  std::function<const std::string&(const Item&)> next;
  /// The admitted sample as held. Runs in the reader's thread: it may move the sample's
  /// arrays, never copy or unpack them. Unset: the sample itself.
  std::function<Item(In&&)> intake;
  /// Fills `out` (its sweep id already set) from `item`, the plan's model code through
  /// pipeline/wire.h's packing; false when it stopped midway on a stop request (nothing is
  /// written). The spec's maker captures the plan.
  std::function<bool(const Item& item, Out& out, const Book& book, StageSteps& steps)> compute;
  unsigned lanes = 1;  ///< announced in presence: orders come in multiples of it
  /// Roles whose presence this stage watches: the orders of a farm that is lost are dropped
  /// from the book, and an idle stage says which of these roles it has none of. Empty: none.
  std::vector<farm::Role> watched;
};

/// An order's route, id, runs and control alphas, copied from the stage's input to its output.
template <class In, class Out>
void copy_order_head(const In& in, Out& out) {
  out.route(in.route());
  out.order_id(in.order_id());
  out.runs(in.runs());
  out.control_alphas(in.control_alphas());
}

template <class In, class Out, class Book = ArrivalOrder<In>>
class Stage {
 public:
  using Spec = StageSpec<In, Out, Book>;
  using Item = typename Spec::Item;

  Stage(ServiceContext& ctx, Spec spec)
      : ctx_(ctx),
        spec_(checked(std::move(spec))),
        presence_(ctx.participant, spec_.role, ctx.name, ctx.sweep_id, std::max(1u, spec_.lanes)),
        steps_(ctx.stop, presence_),
        out_writer_(ctx.participant, spec_.next_role),
        in_(
            ctx.participant,
            [this](In& sample, const auto& info) {
              if (drops_.admit(check(sample, ctx_.plan, ctx_.sweep_id, sender_instance(info)), info, spec_.input_what) &&
                  drops_.admit(destination(sample.route()), info, spec_.input_what)) {
                // Its arrays taken over, not copied.
                inbox_.push(held(std::move(sample)));
              }
            },
            {partition_of(farm::role_name(spec_.role), ctx.instance)}) {
    if (!spec_.watched.empty()) {
      watch_.emplace(ctx.participant, ctx.sweep_id, drops_, [this](const PresenceEvent& e) { inbox_.push(e); },
                     spec_.watched);
    }
    spdlog::info("{} {} ready ({} lane(s))", farm::role_name(spec_.role), ctx_.name, std::max(1u, spec_.lanes));
  }

  /// Serves until a stop is requested; 0.
  int run() {
    idle_since_ = Clock::now();
    while (!ctx_.stop.stop_requested()) {
      tick();
      loop_.tick(Clock::now());
      auto taken = inbox_.take();
      for (auto& entry : taken) std::visit([this](auto& x) { this->hold(x); }, entry);
      bool worked = false;
      while (!ctx_.stop.stop_requested()) {
        auto item = loop_.next();
        if (!item || !answer(*item)) break;
        worked = true;
        tick();
      }
      const auto now = Clock::now();
      if (worked) idle_since_ = now;
      log_absence(now);
      // Idle 2 s after work with nothing waiting (between sweeps, mostly): the free heap goes back.
      if (heap_trim_.due(now, worked, loop_.book().waiting() > 0)) malloc_trim(0);
      // Woken at once by whatever is pushed meanwhile (Inbox::push notifies the stop signal).
      if (taken.empty() && !worked) ctx_.stop.wait_for(std::chrono::milliseconds(200));
    }
    spdlog::info("{} {}: {} runs done; answered {} of {} admitted orders ({} duplicates); dropped {} samples",
                 farm::role_name(spec_.role), ctx_.name, runs_done_, answered_, loop_.admitted(), loop_.duplicates(), drops_.total());
    return 0;
  }

 private:
  using Clock = std::chrono::steady_clock;
  using Entry = std::variant<PresenceEvent, Item>;

  /// Before any reader exists: a spec missing a part would fail in a listener thread.
  static Spec checked(Spec spec) {
    if (!spec.self || !spec.next || !spec.compute) throw std::logic_error("a stage spec without self, next or compute");
    if (!std::is_same_v<Item, In> && !spec.intake)
      throw std::logic_error("a stage whose book holds other than its samples needs an intake");
    return spec;
  }

  void tick() {
    presence_.assert_alive();
    out_writer_.release_unmatched();
  }

  Refusal destination(const sweep::OrderRoute& route) const {
    const std::string& self = spec_.self(route);
    if (self != ctx_.instance)
      return fmt::format("routed through {} {}, this is {}", farm::role_name(spec_.role), self, ctx_.instance);
    return std::nullopt;
  }

  Item held(In&& sample) const {
    if constexpr (std::is_same_v<Item, In>) {
      if (!spec_.intake) return std::move(sample);
    }
    return spec_.intake(std::move(sample));
  }

  void hold(Item& item) { loop_.admit(std::move(item)); }

  void hold(const PresenceEvent& e) {
    const auto now = Clock::now();
    switch (e.kind) {
      case PresenceEvent::Kind::kSeen: loop_.seen(e.member, now); break;
      case PresenceEvent::Kind::kAlive: loop_.alive(e.member.instance, now); break;
      case PresenceEvent::Kind::kLost: {
        const farm::Member* m = loop_.peers().find(e.member.instance);
        const std::string who = m ? farm::describe(*m) : e.member.instance;
        if (const auto dropped = loop_.lost(e.member.instance, now)) spdlog::warn("farm {} lost; {} of its orders dropped", who, *dropped);
        break;
      }
    }
  }

  /// False when a stop was requested midway.
  bool answer(const Item& item) {
    Out& out = out_;  // reused: its arrays keep their capacity
    out.sweep_id(ctx_.sweep_id);
    if (!spec_.compute(item, out, loop_.book(), steps_)) return false;
    if (!out_writer_.write(spec_.next(item), out)) {
      spdlog::warn("the output of order {} was not written; the farm re-issues it when overdue", out.order_id());
    } else {
      ++answered_;
    }
    runs_done_ += out.runs().size();
    return true;
  }

  /// Idle for a while: say which watched roles the sweep is missing, and since when.
  void log_absence(Clock::time_point now) {
    if (!watch_ || now - idle_since_ < std::chrono::seconds(5) || now - absence_logged_ < std::chrono::seconds(10)) return;
    absence_logged_ = now;
    std::string missing;
    for (farm::Role r : spec_.watched) {
      if (loop_.peers().alive_count(r) > 0) continue;
      const auto since = loop_.peers().absent_since(r);
      missing += fmt::format("{}{} (none alive{})", missing.empty() ? "" : ", ", farm::role_name(r),
                             since ? fmt::format(" for {:.0f} s", std::chrono::duration<double>(now - *since).count()) : " yet");
    }
    const double idle_s = std::chrono::duration<double>(now - idle_since_).count();
    const char* role = farm::role_name(spec_.role);
    if (!missing.empty()) {
      spdlog::warn("{} {}: no work for {:.0f} s; waiting for {}", role, ctx_.name, idle_s, missing);
    } else if (loop_.book().waiting() > 0) {
      spdlog::warn("{} {}: {} order(s) wait for their control set", role, ctx_.name, loop_.book().waiting());
    } else {
      spdlog::info("{} {}: no work for {:.0f} s", role, ctx_.name, idle_s);
    }
  }

  ServiceContext& ctx_;
  const Spec spec_;
  DropLog drops_;
  farm::StageLoop<Book> loop_;  ///< the book, the watched roles' presence, the counts
  std::uint64_t answered_ = 0;
  std::uint64_t runs_done_ = 0;
  Clock::time_point idle_since_;
  util::IdleTrim heap_trim_{std::chrono::seconds(2)};
  Clock::time_point absence_logged_{};
  Inbox<Entry> inbox_{ctx_.stop};
  KeptAlive presence_;
  StageSteps steps_;
  Out out_;
  RoutedWriter<Out> out_writer_;
  // Readers last: destroyed first, before what their callbacks use.
  Reader<In> in_;
  std::optional<PresenceWatch> watch_;
};

}  // namespace updraft::pipeline
