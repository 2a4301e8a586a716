// updraft-atmosphere: the air's truth. Sweep mode (a pipeline::Stage): the vertical and horizontal
// air velocity of each work order's data sets, pushed to the glider of its route. Live mode: the air at
// each glider's position in the experiment's thermal field.
#include <spdlog/spdlog.h>

#include <cmath>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "pipeline/stages.h"
#include "dds/wire.h"
#include "pipeline/service.h"
#include "simulation/live.h"

namespace {

namespace dds = updraft::dds;
namespace pipeline = updraft::pipeline;
namespace msg = updraft::msg;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;
namespace experiment = updraft::experiment;
namespace simulation = updraft::simulation;
namespace physics = updraft::physics;
using namespace std::chrono_literals;

/// Live mode: the air's truth at each glider's position, from the experiment's thermal
/// field, one answer per fleet and step into the fleet's partition; and the field itself
/// (thermal centres, radii, peak updraft) once a simulated second, for views and scoring.
class LiveAtmosphere {
 public:
  explicit LiveAtmosphere(pipeline::ServiceContext& ctx)
      : ctx_(ctx),
        field_(simulation::make_thermal_field(ctx.spec)),
        reference_height_m_(ctx.spec.proto.live().start_altitude_m()),
        presence_(ctx.participant, farm::Role::kAtmosphere, ctx.name, ctx.sweep_id),
        air_(ctx.participant, "glider"),
        thermals_(ctx.participant),
        positions_(ctx.participant, [this](const msg::GliderPositionBatch& p, const auto& info) {
          if (drops_.admit(dds::check(p), info, "glider positions")) inbox_.push(p);
        }) {
    spdlog::info("live: {} thermals", field_.size());
    publish_field(0);
  }

  int run() {
    inbox_.serve([this](const msg::GliderPositionBatch& p) { answer(p); },
                 [this] {
                   presence_.assert_alive();
                   // A fleet that left takes its partition's writer with it (fleets come and go).
                   if (const std::size_t n = air_.release_unmatched(); n > 0) {
                     freed_ += n;
                     spdlog::info("freed {} fleet writer(s) whose reader left; {} kept", n, air_.size());
                   }
                 });
    spdlog::info("answered {} position batches ({} aircraft positions), dropped {}; {} fleet writer(s) kept, {} freed "
                 "after their fleet left",
                 answered_, positions_answered_, drops_.total(), air_.size(), freed_);
    return 0;
  }

 private:
  void answer(const msg::GliderPositionBatch& p) {
    const double t_s = static_cast<double>(p.time_us()) / 1e6;
    msg::LiveAirBatch& a = air_sample_;  // reused: its arrays keep their capacity
    a.fleet(p.fleet());
    a.step(p.step());
    a.time_us(p.time_us());
    a.aircraft_id(p.aircraft_id());
    a.vertical_m_s().resize(p.aircraft_id().size());
    for (std::size_t i = 0; i < p.aircraft_id().size(); ++i) {
      a.vertical_m_s()[i] = field_.vertical_m_s(p.x_m()[i], p.y_m()[i], std::max(0.0, p.z_m()[i]), t_s);
    }
    a.wind_east_m_s(field_.config().wind_east_m_s);
    a.wind_north_m_s(field_.config().wind_north_m_s);
    if (air_.write(p.fleet(), a)) {
      ++answered_;
      positions_answered_ += p.aircraft_id().size();
    }
    if (p.time_us() >= field_published_us_ + 1000000) publish_field(p.time_us());
  }

  void publish_field(std::uint64_t time_us) {
    msg::LiveThermalField f;
    f.time_us(time_us);
    f.reference_height_m(reference_height_m_);
    for (const auto& v : field_.views(reference_height_m_, static_cast<double>(time_us) / 1e6)) {
      f.x_m().push_back(v.x_m);
      f.y_m().push_back(v.y_m);
      f.radius_m().push_back(v.radius_m);
      f.peak_m_s().push_back(v.peak_m_s);
    }
    if (!thermals_.write(f)) spdlog::warn("the thermal field at {} us was not written (readers lagging)", time_us);
    field_published_us_ = time_us;
  }

  pipeline::ServiceContext& ctx_;
  const physics::ThermalField field_;
  const double reference_height_m_;
  dds::DropLog drops_;
  std::uint64_t answered_ = 0;
  std::uint64_t positions_answered_ = 0;
  std::uint64_t field_published_us_ = 0;
  std::size_t freed_ = 0;
  msg::LiveAirBatch air_sample_;
  dds::Inbox<msg::GliderPositionBatch> inbox_{ctx_.stop};
  dds::Presence presence_;
  dds::RoutedWriter<msg::LiveAirBatch> air_;
  dds::Writer<msg::LiveThermalField> thermals_;
  dds::Reader<msg::GliderPositionBatch> positions_;  // last: destroyed first
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  CLI::App app{"updraft-atmosphere: the air's truth for dataset requests"};
  updraft::dds::add_service_options(app, options);
  bool live = false;
  app.add_flag("--live", live, "live mode: air at the gliders' positions from the experiment's thermal field");
  CLI11_PARSE(app, argc, argv);
  if (live && !updraft::dds::one_experiment(options, "--live")) return 2;
  updraft::dds::exit_fast(updraft::pipeline::run_service("updraft-atmosphere", options, [&](updraft::pipeline::ServiceContext& ctx) {
    return live ? LiveAtmosphere(ctx).run() : updraft::pipeline::Stage(ctx, updraft::pipeline::atmosphere_stage(ctx.plan)).run();
  }));
}
