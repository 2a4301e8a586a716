// Live pipeline benchmark (prints figures; not a test). Two hops each way, side by side:
//   pipeline: flight state --> updraft-detector (its own process) --> detection back here
//   raw:      flight state --> a bare echo process (same QoS, same UDP transport) --> back
// Latency p50/p99 over sequential round trips, and throughput of a burst, as ratios.
// Usage: live_bench --model MODEL.pb --experiment EXP [--domain D] [--states N]
//        live_bench --echo --experiment EXP --domain D    (the raw echo, started by the above)
#include <signal.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <mutex>

#include "dds/pubsub.h"
#include "dds/service.h"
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

int echo_main(udds::Participant& p, udds::StopSignal& stop) {
  udds::Writer<msg::LiveFlightState> back(p, {}, udds::profile::kLive, kRawBack);
  udds::Reader<msg::LiveFlightState> in(p, [&](const msg::LiveFlightState& s, const auto&) { back.write(s); }, {}, {},
                                       udds::profile::kLive, kRawOut);
  while (!stop.wait_for(200ms)) {
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"live pipeline benchmark"};
  std::string model, experiment;
  int domain = 95;
  std::size_t n = 2000;
  bool echo = false;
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

  const std::string bin = updraft::executable_dir();
  const std::string d = std::to_string(domain);
  updraft::Subprocess echo_process({bin + "/live_bench", "--echo", "--experiment", experiment, "--domain", d});
  updraft::Subprocess detector_process({bin + "/updraft-detector", experiment, "--model", model, "--domain", d,
                                        "--log-level", "warn"});
  Arrivals raw, pipe;
  udds::Writer<msg::LiveFlightState> raw_out(p, {}, udds::profile::kLive, kRawOut);
  udds::Reader<msg::LiveFlightState> raw_back(p, [&](const msg::LiveFlightState& s, const auto&) { raw.arrived(s.time_us()); },
                                             {}, {}, udds::profile::kLive, kRawBack);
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
