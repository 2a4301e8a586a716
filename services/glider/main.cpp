// updraft-glider: steady glide and sensors. Sweep mode: flies each order's air and pushes
// what the aircraft measures (with the teacher values of training) to the worker of its
// route. Live mode: flies a route step by step through the air the atmosphere reports.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <map>
#include <optional>
#include <thread>
#include <memory>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "pipeline/stages.h"
#include "dds/wire.h"
#include "pipeline/service.h"
#include "simulation/live.h"
#include "util/error.h"
#include "util/histogram.h"
#include "util/units.h"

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

struct LiveOptions {
  std::string aircraft_id = "g1";  ///< one aircraft of this id, unless a fleet
  unsigned fleet = 0;              ///< >0: this many aircraft, ids <prefix><first> ...
  std::string id_prefix = "g";
  unsigned first = 1;
  double alpha_deg = 0.0;
  double start_north_m = 0.0;  ///< of the first aircraft; the others glider_spacing_m apart
  std::optional<double> real_time_factor;  ///< overrides the live block's (0 = as fast as answered)
};

/// What a live flight has flown: each aircraft's pose, its sensors' random stream and the
/// next step. It outlives the participant, so that a glider whose participant is renewed
/// mid-flight (a Discovery Server lost, a secure handshake hung: dds::with_participant_renewal)
/// goes on from the step it had reached, with the same noise, instead of flying it again.
struct Fleet {
  struct Aircraft {
    std::string id;
    updraft::Rng rng;
    physics::RouteFlight flight;
  };
  std::vector<Aircraft> aircraft;
  std::uint32_t next_step = 0;  ///< the first not yet flown by every aircraft

  Fleet(const experiment::ExperimentSpec& spec, const LiveOptions& o) {
    const double alpha_rad = updraft::deg_to_rad(o.alpha_deg);
    if (!spec.aircraft.covers(alpha_rad)) {
      throw updraft::InputError(fmt::format("--alpha-deg {} is outside the aircraft's polar", o.alpha_deg));
    }
    const auto& live = spec.proto.live();
    const auto route = simulation::make_route(spec);
    const unsigned n = o.fleet > 0 ? o.fleet : 1;
    for (unsigned i = 0; i < n; ++i) {
      const std::string id = o.fleet > 0 ? fmt::format("{}{}", o.id_prefix, o.first + i) : o.aircraft_id;
      const double north_m = o.start_north_m + i * live.glider_spacing_m();
      aircraft.push_back({id, updraft::Rng(updraft::derive_seed(live.seed(), updraft::name_key(id))),
                          physics::RouteFlight(spec.aircraft, alpha_rad, route,
                                               {0.0, 0.0, north_m, live.start_altitude_m(), 0.0, 0.0})});
    }
  }
  bool all_finished() const {
    return std::all_of(aircraft.begin(), aircraft.end(), [](const Aircraft& a) { return a.flight.finished(); });
  }
};

/// Live mode: flies the experiment's route on a simulation clock, one aircraft or a fleet.
/// Each step it tells the atmosphere where its aircraft are (one sample for all), flies one
/// step each in the air it is told of, and publishes what each aircraft's sensors measure.
/// One is made for each participant; the fleet it flies is the process's.
class LiveGlider {
 public:
  LiveGlider(pipeline::ServiceContext& ctx, const LiveOptions& o, Fleet& fleet)
      : ctx_(ctx),
        options_(o),
        sensors_(ctx.spec.aircraft, ctx.spec.noise),
        aircraft_(fleet.aircraft),
        fleet_(fleet),
        presence_(ctx.participant, farm::Role::kGlider, ctx.name, ctx.sweep_id),
        positions_(ctx.participant),
        states_(ctx.participant),
        air_(
            ctx.participant, [this](const msg::LiveAirBatch& a, const auto& info) { on_air(a, info); },
            {dds::partition_of("glider", ctx.instance)}) {}

  int run() {
    const auto& live = ctx_.spec.proto.live();
    const double dt_s = live.step_s();
    const double rtf = options_.real_time_factor.value_or(live.real_time_factor());
    const auto steps = static_cast<std::uint32_t>(std::llround(live.duration_s() / dt_s));
    // Wait for the atmosphere before the clock starts.
    if (!positions_.wait_for_readers(1, std::chrono::seconds(30))) throw std::runtime_error("no atmosphere answered");
    // States written before a detector's reader matched would be lost to it.
    if (!states_.wait_for_readers(1, std::chrono::seconds(10))) {
      spdlog::warn("{}: nobody reads the flight states yet; flying anyway", ctx_.name);
    }
    const auto wall_start = std::chrono::steady_clock::now();
    updraft::DurationHistogram lag;  // how late each step ended past its due time
    std::uint32_t step = fleet_.next_step;
    const std::uint32_t first_step = step;
    const double first_t_s = aircraft_.front().flight.pose().t_s;  // the clock restarts from here
    if (first_step > 0) spdlog::info("{}: going on from step {} ({:.1f} s flown)", ctx_.name, first_step, first_t_s);
    msg::GliderPositionBatch p;
    p.fleet(ctx_.instance);
    for (const auto& a : aircraft_) p.aircraft_id().push_back(a.id);
    for (; step < steps && !fleet_.all_finished() && !ctx_.stop.stop_requested(); fleet_.next_step = ++step) {
      presence_.assert_alive();
      const double t_s = aircraft_.front().flight.pose().t_s;
      p.step(step);
      p.time_us(static_cast<std::uint64_t>(std::llround(t_s * 1e6)));
      p.x_m().clear();
      p.y_m().clear();
      p.z_m().clear();
      for (const auto& a : aircraft_) {
        p.x_m().push_back(a.flight.pose().x_m);
        p.y_m().push_back(a.flight.pose().y_m);
        p.z_m().push_back(a.flight.pose().z_m);
      }
      std::optional<msg::LiveAirBatch> air;
      for (int attempt = 0; attempt < 10 && !air && !ctx_.stop.stop_requested(); ++attempt) {
        if (!positions_.write(p)) spdlog::warn("positions of step {} not written (the atmosphere lags); trying again", step);
        air = wait_air(step, std::chrono::milliseconds(attempt == 0 ? 1000 : 3000));
      }
      if (!air) break;
      for (std::size_t i = 0; i < aircraft_.size(); ++i) {
        auto& a = aircraft_[i];
        if (a.flight.finished()) continue;
        const auto truth = a.flight.step(dt_s, {air->vertical_m_s()[i], air->wind_east_m_s(), air->wind_north_m_s()});
        const auto m = sensors_.measure(truth, a.rng);
        const auto& now = a.flight.pose();
        if (!states_.write(dds::live_state(a.id, static_cast<std::uint64_t>(std::llround(now.t_s * 1e6)), now.x_m, now.y_m,
                                           now.z_m, m)))
          ++unwritten_;
      }
      if (rtf > 0) {
        const auto due = wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                          std::chrono::duration<double>((t_s - first_t_s + dt_s) / rtf));
        lag.add(std::chrono::duration<double>(std::chrono::steady_clock::now() - due).count());
        std::this_thread::sleep_until(due);
      }
    }
    // Flown: a renewal asked for from here on would find nothing left to fly.
    if (step == steps || fleet_.all_finished()) ctx_.stop.finish_work();
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    const auto& last = aircraft_.front().flight.pose();
    spdlog::info("{}: flew {} steps of {} aircraft ({:.1f} s simulated) in {:.2f} s wall ({:.0f} flight states/s), "
                 "first at ({:.0f}, {:.0f}, {:.0f}) m",
                 ctx_.name, step - first_step, aircraft_.size(), last.t_s - first_t_s, wall_s,
                 wall_s > 0 ? static_cast<double>(step - first_step) * static_cast<double>(aircraft_.size()) / wall_s : 0.0,
                 last.x_m,
                 last.y_m, last.z_m);
    if (rtf > 0) {
      // Held: 99 % of the steps ended within their own slot, and the flight took its time.
      const double slot_s = dt_s / rtf;
      const bool held = lag.quantile_s(0.99) < slot_s && wall_s < (last.t_s - first_t_s + dt_s) / rtf + slot_s;
      spdlog::info("{}: real time x{}: steps ended late by p50 {:.1f} ms, p99 {:.1f} ms, worst {:.1f} ms ({})", ctx_.name,
                   rtf, 1e3 * lag.quantile_s(0.5), 1e3 * lag.quantile_s(0.99), 1e3 * lag.max_s(),
                   held ? "kept real time" : "behind real time");
    }
    if (unwritten_ > 0) spdlog::warn("{}: {} flight states not written (readers lagging)", ctx_.name, unwritten_);
    // What was written still reaches every matched reader (see updraft-detector).
    if (!states_.wait_for_acknowledgments(std::chrono::seconds(2)))
      spdlog::warn("{}: stopping before every reader acknowledged the last flight states (2 s)", ctx_.name);
    return step == steps || fleet_.all_finished() ? 0 : 1;
  }

 private:

  void on_air(const msg::LiveAirBatch& a, const eprosima::fastdds::dds::SampleInfo& info) {
    if (!drops_.admit(dds::check(a), info, "live air") || a.fleet() != ctx_.instance) return;
    if (a.aircraft_id().size() != aircraft_.size()) return;  // not an answer to our positions
    {
      std::lock_guard lock(mutex_);
      answers_[a.step()] = a;
    }
    cv_.notify_all();
  }

  std::optional<msg::LiveAirBatch> wait_air(std::uint32_t step, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [&] { return answers_.count(step) > 0; })) return std::nullopt;
    auto a = std::move(answers_[step]);
    answers_.erase(answers_.begin(), answers_.upper_bound(step));
    return a;
  }

  pipeline::ServiceContext& ctx_;
  const LiveOptions options_;
  const physics::SensorModel sensors_;
  std::vector<Fleet::Aircraft>& aircraft_;
  Fleet& fleet_;
  std::uint64_t unwritten_ = 0;  ///< flight states the writer refused (readers lagging)
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::uint32_t, msg::LiveAirBatch> answers_;
  dds::DropLog drops_;
  dds::Presence presence_;
  dds::Writer<msg::GliderPositionBatch> positions_;
  dds::Writer<msg::LiveFlightState> states_;
  dds::Reader<msg::LiveAirBatch> air_;  // last: destroyed first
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
  app.add_option("--fleet", live_options.fleet, "live: fly this many aircraft (ids <prefix><first> ...), glider_spacing_m apart")
      ->check(CLI::Range(1u, 100000u));
  app.add_option("--id-prefix", live_options.id_prefix, "live, fleet: aircraft id prefix")->capture_default_str();
  app.add_option("--first", live_options.first, "live, fleet: number of the first aircraft")->capture_default_str();
  app.add_option("--real-time-factor", live_options.real_time_factor,
                 "live: simulated seconds per wall second (0 = as fast as the air is answered; default: the live block's)")
      ->check(CLI::Range(0.0, 1000.0));
  CLI11_PARSE(app, argc, argv);
  if (live && !updraft::dds::one_experiment(options, "--live")) return 2;
  std::optional<Fleet> fleet;
  updraft::dds::exit_fast(updraft::pipeline::run_service("updraft-glider", options, [&](updraft::pipeline::ServiceContext& ctx) {
    if (!live) return updraft::pipeline::Stage(ctx, updraft::pipeline::glider_stage(ctx.plan)).run();
    if (!fleet) fleet.emplace(ctx.spec, live_options);  // the first participant's; a renewed one goes on with it
    return LiveGlider(ctx, live_options, *fleet).run();
  }));
}
