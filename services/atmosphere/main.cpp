// updraft-atmosphere: the air's truth. Sweep mode: the vertical and horizontal air velocity
// of each work order's data sets, pushed to the glider of its route. Live mode: the air at
// each glider's position in the experiment's thermal field.
#include <spdlog/spdlog.h>

#include <cmath>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "experiment/live.h"

namespace {

namespace dds = updraft::dds;
namespace msg = updraft::msg;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;
namespace experiment = updraft::experiment;
namespace physics = updraft::physics;
using namespace std::chrono_literals;

/// Sweep mode: answers each work order routed through this instance with the air's truth
/// for its runs' training sets and its control sets, to the glider the route names.
class Atmosphere {
 public:
  explicit Atmosphere(dds::ServiceContext& ctx)
      : ctx_(ctx),
        presence_(ctx.participant, farm::Role::kAtmosphere, ctx.name, ctx.sweep_id),
        air_(ctx.participant, "glider"),
        orders_(
            ctx.participant,
            [this](const sweep::WorkOrder& o, const auto& info) {
              if (drops_.admit(dds::check(o, ctx_.spec, ctx_.sweep_id, dds::sender_instance(info)), info, "a work order") &&
                  drops_.admit(destination(o.route()), info, "a work order")) {
                inbox_.push(o);
              }
            },
            {dds::partition_of("atmosphere", ctx.instance)}) {}

  int run() {
    inbox_.serve([this](const sweep::WorkOrder& o) { answer(o); },
                 [this] {
                   presence_.assert_alive();
                   air_.release_unmatched();
                 });
    spdlog::info("answered {} work orders, dropped {}", answered_, drops_.total());
    return 0;
  }

 private:
  dds::Refusal destination(const sweep::OrderRoute& route) const {
    if (route.atmosphere() != ctx_.instance) return fmt::format("routed through atmosphere {}, this is {}", route.atmosphere(), ctx_.instance);
    return std::nullopt;
  }

  void answer(const sweep::WorkOrder& o) {
    sweep::AirBatch batch;
    batch.sweep_id(ctx_.sweep_id);
    batch.route(o.route());
    batch.order_id(o.order_id());
    batch.runs(o.runs());
    batch.control_alphas(o.control_alphas());
    dds::fill_air(batch, ctx_.spec);
    if (!air_.write(o.route().glider(), batch)) {
      spdlog::warn("air for order {} not written; the farm re-issues it when overdue", o.order_id());
      return;
    }
    ++answered_;
  }

  dds::ServiceContext& ctx_;
  dds::DropLog drops_;
  std::uint64_t answered_ = 0;
  dds::Inbox<sweep::WorkOrder> inbox_{ctx_.stop};
  dds::Presence presence_;
  dds::RoutedWriter<sweep::AirBatch> air_;
  dds::Reader<sweep::WorkOrder> orders_;  // last: destroyed first, before what it uses
};

/// Live mode: the air's truth at each glider's position, from the experiment's thermal field.
class LiveAtmosphere {
 public:
  explicit LiveAtmosphere(dds::ServiceContext& ctx)
      : ctx_(ctx),
        field_(experiment::make_thermal_field(ctx.spec)),
        air_(ctx.participant),
        positions_(ctx.participant, [this](const msg::GliderPosition& p, const auto& info) { on_position(p, info); }) {
    spdlog::info("live: {} thermals", field_.size());
  }

  int run() {
    inbox_.serve([this](const msg::GliderPosition& p) { answer(p); });
    spdlog::info("answered {} positions, dropped {}", answered_, drops_.total());
    return 0;
  }

 private:
  void on_position(const msg::GliderPosition& p, const eprosima::fastdds::dds::SampleInfo& info) {
    if (drops_.admit(dds::check(p), info, "a glider position")) inbox_.push(p);
  }

  void answer(const msg::GliderPosition& p) {
    const double t_s = static_cast<double>(p.time_us()) / 1e6;
    msg::LiveAir a;
    a.aircraft_id(p.aircraft_id());
    a.step(p.step());
    a.time_us(p.time_us());
    a.vertical_m_s(field_.vertical_m_s(p.x_m(), p.y_m(), std::max(0.0, p.z_m()), t_s));
    a.wind_east_m_s(field_.config().wind_east_m_s);
    a.wind_north_m_s(field_.config().wind_north_m_s);
    if (air_.write(a)) ++answered_;
  }

  dds::ServiceContext& ctx_;
  const physics::ThermalField field_;
  dds::DropLog drops_;
  std::uint64_t answered_ = 0;
  dds::Inbox<msg::GliderPosition> inbox_{ctx_.stop};
  dds::Writer<msg::LiveAir> air_;
  dds::Reader<msg::GliderPosition> positions_;  // last: destroyed first
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  CLI::App app{"updraft-atmosphere: the air's truth for dataset requests"};
  updraft::dds::add_service_options(app, options);
  bool live = false;
  app.add_flag("--live", live, "live mode: air at the gliders' positions from the experiment's thermal field");
  CLI11_PARSE(app, argc, argv);
  return updraft::dds::run_service("updraft-atmosphere", options, [&](updraft::dds::ServiceContext& ctx) {
    return live ? LiveAtmosphere(ctx).run() : Atmosphere(ctx).run();
  });
}
