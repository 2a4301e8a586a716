// updraft-atmosphere: answers dataset requests with the air's truth (vertical and
// horizontal air velocity) for a run's training or control set.
#include <spdlog/spdlog.h>

#include <cmath>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "experiment/live.h"

namespace {

namespace dds = updraft::dds;
namespace msg = updraft::msg;
namespace experiment = updraft::experiment;
namespace physics = updraft::physics;
using namespace std::chrono_literals;

class Atmosphere {
 public:
  explicit Atmosphere(dds::ServiceContext& ctx)
      : ctx_(ctx),
        air_(ctx.participant),
        requests_(ctx.participant, [this](const msg::DatasetRequest& r, const auto& info) { on_request(r, info); }) {}

  int run() {
    inbox_.serve([this](const msg::DatasetRequest& r) { answer(r); });
    spdlog::info("answered {} dataset requests, dropped {}", answered_, drops_.total());
    return 0;
  }

 private:
  void on_request(const msg::DatasetRequest& r, const eprosima::fastdds::dds::SampleInfo& info) {
    if (auto why = dds::check(r, ctx_.spec, ctx_.sweep_id)) {
      if (drops_.drop(dds::writer_id(info))) spdlog::warn("dropped a dataset request from writer {}: {}", dds::writer_id(info), *why);
      return;
    }
    inbox_.push(r);
  }

  void answer(const msg::DatasetRequest& r) {
    const experiment::RunKey key{r.alpha_index(), r.run_index()};
    auto air = experiment::generate_air(ctx_.spec, key, dds::dataset_of(r.dataset()));
    msg::AirBatch batch;
    batch.sweep_id(ctx_.sweep_id);
    batch.requester(r.requester());
    batch.request_id(r.request_id());
    batch.alpha_index(r.alpha_index());
    batch.run_index(r.run_index());
    batch.dataset(r.dataset());
    batch.vertical_air_m_s(std::move(air.vertical_m_s));
    batch.horizontal_air_m_s(std::move(air.horizontal_m_s));
    if (!air_.write(batch)) {
      spdlog::warn("air batch for request {} of {} not written (readers lagging)", r.request_id(), r.requester());
      return;
    }
    ++answered_;
  }

  dds::ServiceContext& ctx_;
  dds::DropLog drops_{"dataset requests"};
  std::uint64_t answered_ = 0;
  dds::Inbox<msg::DatasetRequest> inbox_{ctx_.stop};
  dds::Writer<msg::AirBatch> air_;
  dds::Reader<msg::DatasetRequest> requests_;  // last: destroyed first, before what it uses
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
    const bool ok = !p.aircraft_id().empty() && std::isfinite(p.x_m()) && std::isfinite(p.y_m()) &&
                    std::isfinite(p.z_m()) && std::abs(p.x_m()) < 1e6 && std::abs(p.y_m()) < 1e6 &&
                    p.z_m() > -1000 && p.z_m() < 20000;
    if (!ok) {
      if (drops_.drop(dds::writer_id(info))) spdlog::warn("dropped a glider position from writer {}", dds::writer_id(info));
      return;
    }
    inbox_.push(p);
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
  dds::DropLog drops_{"glider positions"};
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
