#pragma once
/// The one shell of the sweep's pipeline stages: admit -> compute -> push. A stage reads the
/// samples routed into its own partition ("<role>.<instance>"), admits those that pass the
/// wire checks and are addressed to this instance (the rest are dropped and counted, see
/// DropLog), computes its output from each with a pure model function (experiment/order.h,
/// through dds/wire.h's packing), and writes it into the partition of the next stage that
/// the order's route names. Presence is asserted from the serving loop, so a stage that hangs
/// is reported lost. The atmosphere (work order -> air) and the glider (air -> flight states)
/// are this template with their own compute.

#include <spdlog/spdlog.h>

#include <cstdint>
#include <functional>
#include <string>
#include <utility>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"

namespace updraft::dds {

/// What tells one stage from another.
template <class In, class Out>
struct StageSpec {
  farm::Role role;
  const char* input_what;  ///< for the drop log: "a work order"
  const char* next_role;   ///< the receivers' partition prefix: "glider"
  /// This stage's instance, and the next one's, in an order's route.
  std::function<const std::string&(const sweep::OrderRoute&)> self;
  std::function<const std::string&(const sweep::OrderRoute&)> next;
  /// Fills `out` (its route, order and runs already copied from `in`) from `in`.
  std::function<void(const In& in, Out& out, const experiment::SweepPlan& plan)> compute;
};

template <class In, class Out>
class Stage {
 public:
  Stage(ServiceContext& ctx, StageSpec<In, Out> spec)
      : ctx_(ctx),
        spec_(std::move(spec)),
        presence_(ctx.participant, spec_.role, ctx.name, ctx.sweep_id),
        out_writer_(ctx.participant, spec_.next_role),
        in_(
            ctx.participant,
            [this](In& sample, const auto& info) {
              if (drops_.admit(check(sample, ctx_.plan, ctx_.sweep_id, sender_instance(info)), info, spec_.input_what) &&
                  drops_.admit(destination(sample.route()), info, spec_.input_what)) {
                inbox_.push(std::move(sample));  // its arrays taken over, not copied
              }
            },
            {partition_of(farm::role_name(spec_.role), ctx.instance)}) {}

  /// Serves until a stop is requested; 0.
  int run() {
    inbox_.serve([this](const In& in) { answer(in); },
                 [this] {
                   presence_.assert_alive();
                   out_writer_.release_unmatched();
                 });
    spdlog::info("{}: answered {} of {} admitted samples, dropped {}", ctx_.name, answered_, admitted_, drops_.total());
    return 0;
  }

 private:
  Refusal destination(const sweep::OrderRoute& route) const {
    const std::string& self = spec_.self(route);
    if (self != ctx_.instance)
      return fmt::format("routed through {} {}, this is {}", farm::role_name(spec_.role), self, ctx_.instance);
    return std::nullopt;
  }

  void answer(const In& in) {
    ++admitted_;
    Out& out = out_;  // reused: its arrays keep their capacity
    out.sweep_id(ctx_.sweep_id);
    out.route(in.route());
    out.order_id(in.order_id());
    out.runs(in.runs());
    out.control_alphas(in.control_alphas());
    spec_.compute(in, out, ctx_.plan);
    if (!out_writer_.write(spec_.next(in.route()), out)) {
      spdlog::warn("the output of order {} was not written; the farm re-issues it when overdue", in.order_id());
      return;
    }
    ++answered_;
  }

  ServiceContext& ctx_;
  const StageSpec<In, Out> spec_;
  DropLog drops_;
  std::uint64_t admitted_ = 0;
  std::uint64_t answered_ = 0;
  Inbox<In> inbox_{ctx_.stop};
  Presence presence_;
  Out out_;
  RoutedWriter<Out> out_writer_;
  Reader<In> in_;  // last: destroyed first, before what its callback uses
};

}  // namespace updraft::dds
