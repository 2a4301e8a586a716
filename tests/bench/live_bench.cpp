// Live pipeline benchmark (prints figures; not a test). Two hops each way, side by side:
//   pipeline: flight state --> updraft-detector (its own process) --> detection back here
//   raw:      flight state --> a bare echo process (same QoS, same UDP transport) --> back
// Latency p50/p99 over sequential round trips, and throughput of a burst, as ratios.
// Usage: live_bench --model MODEL.pb --experiment EXP [--domain D] [--states N]
//        live_bench --fleet N [--seconds S] --experiment EXP [--domain D]
//            raw Fast DDS at a fleet's rate: N flight states every 0.1 s, one per aircraft,
//            to the echo and back; prints whether the echo kept up and the latency, for
//            comparing with `updraft live --gliders N` (scripts/bench-live --fleet)
//        live_bench --echo --experiment EXP --domain D    (the raw echo, started by the above)
#include <signal.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "util/histogram.h"
#include "util/subprocess.h"

namespace udds = updraft::dds;
namespace msg = updraft::msg;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

const udds::TopicNaming kRawOut{"updraft/bench/raw_out", ""};
const udds::TopicNaming kRawBack{"updraft/bench/raw_back", ""};

std::uint64_t now_us() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch()).count());
}

msg::LiveFlightState state(std::uint64_t t_us, double w) {
  msg::LiveFlightState s;
  s.aircraft_id("bench");
  s.time_us(t_us);
  s.airspeed_m_s(4.5);
  s.horizontal_airspeed_m_s(4.49);
  s.ground_speed_m_s(4.49);
  s.vertical_speed_m_s(w - 0.3);
  s.alpha_rad(0.0);
  s.lift_to_drag(14.0);
  s.glide_angle_rad(0.07);
  s.flight_path_angle_rad((w - 0.3) / 4.49);
  return s;
}

/// Counts arrivals and records one-way-and-back latencies keyed by the sent timestamp.
struct Arrivals {
  std::mutex mutex;
  std::condition_variable cv;
  std::size_t count = 0;
  std::uint64_t last_stamp = 0;
  void arrived(std::uint64_t stamp) {
    {
      std::lock_guard lock(mutex);
      ++count;
      last_stamp = stamp;
    }
    cv.notify_all();
  }
  bool wait_count(std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return count >= n; });
  }
};

struct Figures {
  double p50_us, p99_us, per_s;
};

template <class Send>
Figures measure(Arrivals& a, Send send, std::size_t n, std::size_t warmup) {
  // Warm-up: fills the detector's window and the discovery caches.
  for (std::size_t i = 0; i < warmup; ++i) {
    const std::size_t before = a.count;
    send(now_us());
    a.wait_count(before + 1, 2s);
  }
  std::vector<double> lat;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t before = a.count;
    const std::uint64_t t0 = now_us();
    send(t0);
    if (!a.wait_count(before + 1, 2s)) continue;
    lat.push_back(static_cast<double>(now_us() - t0));
  }
  std::sort(lat.begin(), lat.end());
  const auto pct = [&](double p) { return lat.empty() ? 0.0 : lat[static_cast<std::size_t>(p * (lat.size() - 1))]; };
  // Burst: as fast as possible, then wait for all.
  const std::size_t before = a.count;
  const auto t0 = Clock::now();
  for (std::size_t i = 0; i < n; ++i) send(now_us());
  a.wait_count(before + n, 30s);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  return {pct(0.5), pct(0.99), static_cast<double>(a.count - before) / s};
}

/// N states per 0.1 s step for `seconds`, paced by the wall clock; every echoed state's
/// latency from its source timestamp to its reception here.
int fleet_main(udds::Participant& p, const std::string& bin, const std::string& experiment, int domain, unsigned n,
               double seconds) {
  updraft::Subprocess echo_process({bin + "/live_bench", "--echo", "--experiment", experiment, "--domain",
                                    std::to_string(domain)});
  std::mutex mutex;
  updraft::DurationHistogram latency;
  std::size_t received = 0;
  udds::Writer<msg::LiveFlightState> out(p, {}, udds::profile::kLiveStates, kRawOut);
  udds::Reader<msg::LiveFlightState> back(
      p,
      [&](const msg::LiveFlightState&, const auto& info) {
        std::lock_guard lock(mutex);
        ++received;
        latency.add(udds::seconds_of(info.reception_timestamp) - udds::seconds_of(info.source_timestamp));
      },
      {}, {}, udds::profile::kLiveStates, kRawBack);
  if (!out.wait_for_readers(1, 30s) || !back.wait_for_writers(1, 30s)) {
    std::fprintf(stderr, "live_bench: endpoints did not match\n");
    return 1;
  }
  std::vector<std::string> ids;
  for (unsigned i = 0; i < n; ++i) ids.push_back(fmt::format("g{}", i + 1));
  const auto steps = static_cast<unsigned>(std::llround(seconds / 0.1));
  updraft::DurationHistogram lag;
  const auto t0 = Clock::now();
  std::uint64_t written = 0;
  for (unsigned k = 0; k < steps; ++k) {
    for (const auto& id : ids) {
      auto s = state((k + 1) * 100000ull, 1.0);
      s.aircraft_id(id);
      written += out.write(s) ? 1 : 0;
    }
    const auto due = t0 + std::chrono::microseconds((k + 1) * 100000ull);
    lag.add(std::chrono::duration<double>(Clock::now() - due).count());
    std::this_thread::sleep_until(due);
  }
  // What is still on its way: until nothing came for a second (10 s at most).
  std::size_t last = 0;
  for (int i = 0; i < 10; ++i) {
    std::this_thread::sleep_for(1s);
    std::lock_guard lock(mutex);
    if (received == last) break;
    last = received;
  }
  echo_process.stop(10s);
  std::lock_guard lock(mutex);
  const bool held = lag.quantile_s(0.99) < 0.1 && received == static_cast<std::size_t>(steps) * n;
  std::printf("raw fleet %u: %llu written, %zu echoed back; step lag p99 %.1f ms; latency p50 %.1f ms, p99 %.1f ms, "
              "worst %.1f ms; %s\n",
              n, static_cast<unsigned long long>(written), received, 1e3 * lag.quantile_s(0.99),
              1e3 * latency.quantile_s(0.5), 1e3 * latency.quantile_s(0.99), 1e3 * latency.max_s(),
              held ? "kept real time" : "behind real time");
  return 0;
}

int echo_main(udds::Participant& p, udds::StopSignal& stop) {
  // As the detector does: the listener hands each sample to the service's thread, which
  // writes it back (stamped with its source time, as a detection is).
  struct Received {
    msg::LiveFlightState state;
    eprosima::fastrtps::Time_t source_time;
  };
  udds::Inbox<Received> inbox(stop);
  udds::Writer<msg::LiveFlightState> back(p, {}, udds::profile::kLiveStates, kRawBack);
  udds::Reader<msg::LiveFlightState> in(
      p,
      [&](const msg::LiveFlightState& s, const auto& info) {
        eprosima::fastrtps::Time_t t;
        t.seconds = info.source_timestamp.seconds();
        t.nanosec = info.source_timestamp.nanosec();
        inbox.push({s, t});
      },
      {}, {}, udds::profile::kLiveStates, kRawOut);
  inbox.serve([&](const Received& r) { back.write(r.state, r.source_time); });
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"live pipeline benchmark"};
  std::string model, experiment;
  int domain = 95;
  std::size_t n = 2000;
  bool echo = false;
  unsigned fleet = 0;
  double seconds = 10.0;
  app.add_option("--fleet", fleet, "raw Fast DDS at the rate of this many gliders at 10 Hz");
  app.add_option("--seconds", seconds, "with --fleet: for this long");
  app.add_option("--model", model);
  app.add_option("--experiment", experiment)->required();
  app.add_option("--domain", domain);
  app.add_option("--states", n);
  app.add_flag("--echo", echo);
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);
  udds::StopSignal stop;
  udds::Participant p(domain, udds::resolve_profiles_file(""), echo ? "bench-echo" : "bench");
  if (echo) return echo_main(p, stop);
  if (fleet > 0) return fleet_main(p, updraft::executable_dir(), experiment, domain, fleet, seconds);

  const std::string bin = updraft::executable_dir();
  const std::string d = std::to_string(domain);
  updraft::Subprocess echo_process({bin + "/live_bench", "--echo", "--experiment", experiment, "--domain", d});
  updraft::Subprocess detector_process({bin + "/updraft-detector", experiment, "--model", model, "--domain", d,
                                        "--log-level", "warn"});
  Arrivals raw, pipe;
  udds::Writer<msg::LiveFlightState> raw_out(p, {}, udds::profile::kLiveStates, kRawOut);
  udds::Reader<msg::LiveFlightState> raw_back(p, [&](const msg::LiveFlightState& s, const auto&) { raw.arrived(s.time_us()); },
                                             {}, {}, udds::profile::kLiveStates, kRawBack);
  udds::Writer<msg::LiveFlightState> states(p);
  udds::Reader<msg::ThermalDetection> detections(p, [&](const msg::ThermalDetection& det, const auto&) {
    pipe.arrived(det.measured_time_us());
  });
  const bool ok = raw_out.wait_for_readers(1, 30s) && raw_back.wait_for_writers(1, 30s) && states.wait_for_readers(1, 30s) &&
                  detections.wait_for_writers(1, 30s);
  int rc = 0;
  if (!ok) {
    std::fprintf(stderr, "live_bench: endpoints did not match\n");
    rc = 1;
  } else {
    const auto r = measure(raw, [&](std::uint64_t t) { raw_out.write(state(t, 1.0)); }, n, 20);
    const auto q = measure(pipe, [&](std::uint64_t t) { states.write(state(t, 1.0)); }, n, 20);
    std::printf("live pipeline over UDP loopback, %zu samples each, 2 cores\n", n);
    std::printf("                     p50 (us)   p99 (us)   burst (samples/s)\n");
    std::printf("raw Fast DDS echo  %10.0f %10.0f %12.0f\n", r.p50_us, r.p99_us, r.per_s);
    std::printf("state -> detection %10.0f %10.0f %12.0f\n", q.p50_us, q.p99_us, q.per_s);
    std::printf("ratio pipeline/raw %10.2f %10.2f %12.2f\n", q.p50_us / r.p50_us, q.p99_us / r.p99_us, q.per_s / r.per_s);
  }
  for (auto* p : {&echo_process, &detector_process}) p->stop(std::chrono::seconds(10));
  return rc;
}
