// updraft-glider: steady glide and sensors. Sweep mode: flies each order's air and pushes
// what the aircraft measures (with the teacher values of training) to the worker of its
// route. Live mode: flies a route step by step through the air the atmosphere reports.
#include <spdlog/spdlog.h>

#include <cmath>
#include <condition_variable>
#include <map>
#include <optional>
#include <thread>
#include <memory>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "experiment/live.h"
#include "util/error.h"
#include "util/units.h"

namespace {

namespace dds = updraft::dds;
namespace msg = updraft::msg;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;
namespace experiment = updraft::experiment;
namespace physics = updraft::physics;
using namespace std::chrono_literals;

/// Sweep mode: flies each air batch routed through this instance and pushes what the
/// aircraft measures, with the teacher values, to the worker the route names.
class Glider {
 public:
  explicit Glider(dds::ServiceContext& ctx)
      : ctx_(ctx),
        presence_(ctx.participant, farm::Role::kGlider, ctx.name, ctx.sweep_id),
        states_(ctx.participant, "worker"),
        air_(
            ctx.participant,
            [this](const sweep::AirBatch& b, const auto& info) {
              if (drops_.admit(dds::check(b, ctx_.spec, ctx_.sweep_id, dds::sender_instance(info)), info, "an air batch") &&
                  drops_.admit(destination(b.route()), info, "an air batch")) {
                inbox_.push(b);
              }
            },
            {dds::partition_of("glider", ctx.instance)}) {}

  int run() {
    inbox_.serve([this](const sweep::AirBatch& b) { fly(b); },
                 [this] {
                   presence_.assert_alive();
                   states_.release_unmatched();
                 });
    spdlog::info("flew {} air batches, dropped {}", flown_, drops_.total());
    return 0;
  }

 private:
  dds::Refusal destination(const sweep::OrderRoute& route) const {
    if (route.glider() != ctx_.instance) return fmt::format("routed through glider {}, this is {}", route.glider(), ctx_.instance);
    return std::nullopt;
  }

  void fly(const sweep::AirBatch& b) {
    sweep::FlightStateBatch& out = out_;  // reused: its arrays keep their capacity
    out.sweep_id(ctx_.sweep_id);
    out.route(b.route());
    out.order_id(b.order_id());
    out.runs(b.runs());
    out.control_alphas(b.control_alphas());
    dds::fill_flight(out, b, ctx_.spec);
    if (!states_.write(b.route().worker(), out)) {
      spdlog::warn("flight states for order {} not written; the farm re-issues it when overdue", b.order_id());
      return;
    }
    ++flown_;
  }

  dds::ServiceContext& ctx_;
  dds::DropLog drops_;
  std::uint64_t flown_ = 0;
  dds::Inbox<sweep::AirBatch> inbox_{ctx_.stop};
  dds::Presence presence_;
  sweep::FlightStateBatch out_;
  dds::RoutedWriter<sweep::FlightStateBatch> states_;
  dds::Reader<sweep::AirBatch> air_;  // last: destroyed first
};

struct LiveOptions {
  std::string aircraft_id = "g1";
  double alpha_deg = 0.0;
  double start_north_m = 0.0;
};

/// Live mode: flies the experiment's route on a simulation clock. Each step it tells the
/// atmosphere where it is, flies one step in the air it is told of, and publishes what its
/// sensors measure.
class LiveGlider {
 public:
  LiveGlider(dds::ServiceContext& ctx, const LiveOptions& o)
      : ctx_(ctx),
        options_(o),
        rng_(updraft::derive_seed(ctx.spec.proto.live().seed(), updraft::name_key(o.aircraft_id))),
        sensors_(ctx.spec.aircraft, ctx.spec.noise),
        flight_(ctx.spec.aircraft, updraft::deg_to_rad(o.alpha_deg), experiment::make_route(ctx.spec),
                {0.0, 0.0, o.start_north_m, ctx.spec.proto.live().start_altitude_m(), 0.0, 0.0}),
        positions_(ctx.participant),
        states_(ctx.participant),
        air_(ctx.participant, [this](const msg::LiveAir& a, const auto& info) { on_air(a, info); }) {
    if (!ctx.spec.aircraft.covers(updraft::deg_to_rad(o.alpha_deg))) {
      throw updraft::InputError(fmt::format("--alpha-deg {} is outside the aircraft's polar", o.alpha_deg));
    }
  }

  int run() {
    const auto& live = ctx_.spec.proto.live();
    const double dt_s = live.step_s();
    const auto steps = static_cast<std::uint32_t>(std::llround(live.duration_s() / dt_s));
    // Wait for the atmosphere before the clock starts.
    if (!positions_.wait_for_readers(1, std::chrono::seconds(30))) throw std::runtime_error("no atmosphere answered");
    // States written before a detector's reader matched would be lost to it.
    if (!states_.wait_for_readers(1, std::chrono::seconds(10))) {
      spdlog::warn("{}: nobody reads the flight states yet; flying anyway", options_.aircraft_id);
    }
    const auto wall_start = std::chrono::steady_clock::now();
    std::uint32_t step = 0;
    for (; step < steps && !flight_.finished() && !ctx_.stop.stop_requested(); ++step) {
      const auto pose = flight_.pose();
      const auto t_us = static_cast<std::uint64_t>(std::llround(pose.t_s * 1e6));
      msg::GliderPosition p;
      p.aircraft_id(options_.aircraft_id);
      p.step(step);
      p.time_us(t_us);
      p.x_m(pose.x_m);
      p.y_m(pose.y_m);
      p.z_m(pose.z_m);
      std::optional<physics::AirAt> air;
      for (int attempt = 0; attempt < 10 && !air && !ctx_.stop.stop_requested(); ++attempt) {
        positions_.write(p);
        air = wait_air(step, std::chrono::milliseconds(attempt == 0 ? 1000 : 3000));
      }
      if (!air) break;
      const auto truth = flight_.step(dt_s, *air);
      const auto m = sensors_.measure(truth, rng_);
      const auto& now = flight_.pose();
      const auto s = dds::live_state(options_.aircraft_id, static_cast<std::uint64_t>(std::llround(now.t_s * 1e6)),
                                     now.x_m, now.y_m, now.z_m, m);
      states_.write(s);
      if (live.real_time_factor() > 0) {
        std::this_thread::sleep_until(wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                       std::chrono::duration<double>(now.t_s / live.real_time_factor())));
      }
    }
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    spdlog::info("{}: flew {} steps ({:.1f} s simulated) in {:.2f} s wall ({:.0f} flight states/s), at ({:.0f}, {:.0f}, "
                 "{:.0f}) m",
                 options_.aircraft_id, step, flight_.pose().t_s, wall_s, wall_s > 0 ? step / wall_s : 0.0,
                 flight_.pose().x_m, flight_.pose().y_m, flight_.pose().z_m);
    return step == steps || flight_.finished() ? 0 : 1;
  }

 private:
  void on_air(const msg::LiveAir& a, const eprosima::fastdds::dds::SampleInfo& info) {
    if (!drops_.admit(dds::check(a), info, "live air") || a.aircraft_id() != options_.aircraft_id) return;
    {
      std::lock_guard lock(mutex_);
      answers_[a.step()] = {a.vertical_m_s(), a.wind_east_m_s(), a.wind_north_m_s()};
    }
    cv_.notify_all();
  }

  std::optional<physics::AirAt> wait_air(std::uint32_t step, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return answers_.count(step) > 0; })) return std::nullopt;
    const auto a = answers_[step];
    answers_.erase(answers_.begin(), answers_.upper_bound(step));
    return a;
  }

  dds::ServiceContext& ctx_;
  const LiveOptions options_;
  updraft::Rng rng_;
  const physics::SensorModel sensors_;
  physics::RouteFlight flight_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::uint32_t, physics::AirAt> answers_;
  dds::DropLog drops_;
  dds::Writer<msg::GliderPosition> positions_;
  dds::Writer<msg::LiveFlightState> states_;
  dds::Reader<msg::LiveAir> air_;  // last: destroyed first
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  CLI::App app{"updraft-glider: steady glide and sensors, air samples in, flight states out"};
  updraft::dds::add_service_options(app, options);
  bool live = false;
  LiveOptions live_options;
  app.add_flag("--live", live, "live mode: fly the experiment's route through its thermal field");
  app.add_option("--aircraft-id", live_options.aircraft_id, "live: this aircraft's id")->capture_default_str();
  app.add_option("--alpha-deg", live_options.alpha_deg, "live: angle of attack flown (the model's)")->capture_default_str();
  app.add_option("--start-north-m", live_options.start_north_m, "live: start this far north of the origin");
  CLI11_PARSE(app, argc, argv);
  return updraft::dds::run_service("updraft-glider", options, [&](updraft::dds::ServiceContext& ctx) {
    return live ? LiveGlider(ctx, live_options).run() : Glider(ctx).run();
  });
}
