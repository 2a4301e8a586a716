#include "dds/service.h"

#include <fastdds/dds/log/Log.hpp>
#include <fmt/format.h>
#include <malloc.h>
#include <signal.h>
#include <sys/resource.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <cstring>
#include <optional>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iterator>
#include <deque>
#include <fstream>
#include <sstream>

#include "dds/security.h"
#include "dds/wire.h"
#include "util/error.h"
#include "util/subprocess.h"
#include "util/wedge_guard.h"

namespace updraft::dds {

void add_service_options(CLI::App& app, ServiceOptions& options) {
  app.add_option("experiment", options.experiments,
                 "experiment file (Protobuf text format); several are swept together as one plan, each into "
                 "<out>/<file stem>")
      ->capture_default_str();
  app.add_option("--name", options.name, "this process's name, for logs and presence (default <host>-<pid>); a "
                                         "restarted process may reuse it: it is a new instance all the same");
  app.add_option("--domain", options.domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  app.add_option("--qos", options.qos, "Fast DDS XML profiles (default: $FASTRTPS_DEFAULT_PROFILES_FILE, else deploy/dds/profiles.xml)");
  app.add_option("--security", options.security,
                 "PKI folder (updraft pki init): authenticate, access-control and encrypt with this role's identity");
  app.add_option("--security-host", options.security_host, "the host whose identity to use (default: this machine's name)");
  app.add_option("--data-sharing-runs", options.data_sharing_runs,
                 "deliver air and flight-state batches of orders of up to this many runs through shared memory "
                 "to readers on this host that share too (Fast DDS data-sharing; off under --security; 0: UDP only)")
      ->check(CLI::Range(0u, 65536u));
  app.add_option("--log-level", options.log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
}

bool one_experiment(const ServiceOptions& options, const std::string& mode) {
  if (options.experiments.size() == 1) return true;
  fmt::print(stderr, "error: {} takes one experiment file, not {}\n", mode, options.experiments.size());
  return false;
}

StopSignal::StopSignal() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, &previous_mask_);
  thread_ = std::thread([this, set] {
    timespec timeout{0, 100'000'000};
    while (!quit_thread_.load()) {
      const int sig = sigtimedwait(&set, nullptr, &timeout);
      if (quit_thread_.load()) break;  // woken by the destructor
      if (sig == SIGINT || sig == SIGTERM) {
        spdlog::info("{} received: stopping", sig == SIGINT ? "SIGINT" : "SIGTERM");
        signalled_.store(true);
        request_stop();
      }
    }
  });
}

StopSignal::~StopSignal() {
  quit_thread_.store(true);
  // Wakes the thread out of its wait at once (a SIGTERM to it alone, which it takes for the
  // wake-up it is), rather than at the end of its 100-ms timeout: on every process's exit path.
  pthread_kill(thread_.native_handle(), SIGTERM);
  thread_.join();
  pthread_sigmask(SIG_SETMASK, &previous_mask_, nullptr);
}

void StopSignal::request_stop() {
  {
    std::lock_guard lock(mutex_);
    stop_.store(true);
  }
  cv_.notify_all();
}

void StopSignal::reset() {
  std::lock_guard lock(mutex_);
  if (!signalled_.load()) stop_.store(false);
}

void StopSignal::notify() {
  {
    std::lock_guard lock(mutex_);
    notified_ = true;
  }
  cv_.notify_all();
}

bool StopSignal::wait_for(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  cv_.wait_for(lock, timeout, [&] { return stop_.load() || notified_; });
  notified_ = false;
  return stop_.load();
}

std::string default_process_id() { return fmt::format("{}-{}", host_name(), getpid()); }

namespace {

/// A bound in seconds from the environment variable `name`, where it is set.
std::optional<std::chrono::milliseconds> bound_from_environment(const char* name) {
  const char* v = std::getenv(name);
  if (!v || !*v) return std::nullopt;
  char* end = nullptr;
  const double s = std::strtod(v, &end);
  if (*end != '\0' || !(s > 0.0) || s > 3600.0) throw InputError(fmt::format("{}='{}': allowed (0, 3600] seconds", name, v));
  return std::chrono::milliseconds(static_cast<long long>(s * 1000.0));
}

}  // namespace

RenewalPolicy RenewalPolicy::from_environment() {
  RenewalPolicy p;
  if (const auto b = bound_from_environment("UPDRAFT_HANDSHAKE_TIMEOUT_S")) p.handshake_bound = *b;
  if (const auto b = bound_from_environment("UPDRAFT_FROZEN_BOUND_S")) p.frozen_bound = *b;
  return p;
}

namespace {

using Steady = std::chrono::steady_clock;
double seconds_since(Steady::time_point t) { return std::chrono::duration<double>(Steady::now() - t).count(); }

}  // namespace

double seconds_since_exec() {
  std::ifstream in("/proc/self/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return 0;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  for (int i = 3; i < 22 && fields >> field; ++i) {
  }
  unsigned long long start_ticks = 0;
  if (!(fields >> start_ticks)) return 0;
  timespec boot{};
  clock_gettime(CLOCK_BOOTTIME, &boot);
  const double now_s = static_cast<double>(boot.tv_sec) + 1e-9 * static_cast<double>(boot.tv_nsec);
  return std::max(0.0, now_s - static_cast<double>(start_ticks) / static_cast<double>(sysconf(_SC_CLK_TCK)));
}

int with_participant_renewal(StopSignal& stop, const std::function<std::unique_ptr<Participant>()>& make,
                             const std::function<int(Participant&)>& body, const RenewalPolicy& policy,
                             ServicePhases* phases) {
  std::deque<std::chrono::steady_clock::time_point> renewals;
  ServicePhases ignored;
  ServicePhases& t = phases ? *phases : ignored;
  // Deleting a participant and making a new one hung once in a renewal storm (a glider, for
  // minutes, deaf to SIGTERM): past the bound the process starts itself again, or, asked to
  // stop meanwhile, exits. Plain write(2): a wedged thread may hold a logger's lock.
  const auto on_wedged = [&stop, &policy] {
    const auto say = [](const char* text) { [[maybe_unused]] auto n = write(STDERR_FILENO, text, std::strlen(text)); };
    if (stop.signalled()) {
      say("error: the old DDS participant's deletion or the new one's creation hung for 30 s (Fast DDS wedged) "
          "after a stop was asked for: exiting\n");
      _exit(1);
    }
    say("error: a new DDS participant was not ready 30 s after the old one's deletion began (Fast DDS wedged): "
        "starting this program again\n");
    util::restart_self(policy.kept_descriptors);
    say("error: cannot start this program again\n");
    _exit(70);
  };
  auto made_at = Steady::now();
  auto participant = make();
  t.participant_s += seconds_since(made_at);
  for (;;) {
    std::atomic<bool> renew{false};
    std::unique_ptr<Participant> probe;  ///< made by the watchdog: a client looking for a server
    // The watchdog sleeps on its own (a wait on `stop` would take the service's wake-ups),
    // and is woken at once when the body returns.
    std::mutex done_mutex;
    std::condition_variable done_cv;
    bool done = false;
    const auto finish = [&] {
      {
        std::lock_guard lock(done_mutex);
        done = true;
      }
      done_cv.notify_all();
    };
    RenewalWatch<Participant> watch(policy, renewals, *participant, probe, make, [&renew, &stop] {
      renew.store(true);
      stop.request_stop();
    }, on_wedged);
    std::thread watchdog([&] {
      for (;;) {
        const auto waited_from = std::chrono::steady_clock::now();
        {
          std::unique_lock lock(done_mutex);
          if (done_cv.wait_for(lock, std::chrono::milliseconds(250), [&] { return done; })) break;
        }
        if (stop.stop_requested() || stop.work_finished()) break;
        // A 250-ms wait that took longer than a lease: this process was frozen. (The wait
        // alone: making a probe participant may take seconds.)
        const auto now = std::chrono::steady_clock::now();
        if (!watch.look(now, now - waited_from)) break;
      }
    });
    int rc = 1;
    const auto body_at = Steady::now();
    try {
      rc = body(*participant);
    } catch (...) {
      finish();
      watchdog.join();
      throw;
    }
    t.body_s += seconds_since(body_at);
    finish();
    watchdog.join();
    // A body that finished its work is not run again (a renewal may have been asked for
    // while it handed the work over).
    const bool renewing = renew.load() && !stop.signalled() && !stop.work_finished();
    std::optional<util::WedgeGuard> guard;
    if (renewing) guard.emplace(kRenewalBound, on_wedged);
    const auto delete_at = Steady::now();
    participant.reset();
    // The old participant's freed heap goes back to the system before the new one is made,
    // rather than stay with glibc (tests/bench/renewal_memory --trim: 1.0 to 1.6 MB between
    // renewals; with the new participant running, within 0.3 MB either way, and flat over
    // ten renewals: they leak nothing there).
    if (renewing) malloc_trim(0);
    t.delete_s += seconds_since(delete_at);
    if (!renewing) {
      if (probe) {
        util::WedgeGuard probe_guard(kRenewalBound, on_wedged);
        probe.reset();
      }
      return rc;
    }
    stop.reset();
    made_at = Steady::now();
    participant = probe ? std::move(probe) : make();
    t.participant_s += seconds_since(made_at);
    guard.reset();
  }
}

void exit_fast(int code) {
  eprosima::fastdds::dds::Log::Flush();  // its asynchronous queue: what the deletions logged
  spdlog::shutdown();
  std::fflush(nullptr);
#if defined(__SANITIZE_ADDRESS__)
  std::exit(code);
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  std::exit(code);
#endif
#endif
  _exit(code);
}

int run_service(const std::string& name, const ServiceOptions& options,
                const std::function<ServiceLoad(unsigned shared_runs)>& load,
                const std::function<int(ServiceContext&)>& body) {
  // Flight-state batches and lock-step blocks are megabytes each, made and freed all the
  // time. glibc would map and unmap each (and trim its heaps), so that every one costs
  // fresh pages from the kernel: keep them in the heap instead.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  auto logger = spdlog::stderr_color_mt(name);
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("%^%l%$ [%n] %v");
  spdlog::set_level(spdlog::level::from_str(options.log_level));
  ServicePhases phases;
  phases.exec_to_main_s = seconds_since_exec();
  try {
    StopSignal stop;
    const int domain = resolve_domain_id(options.domain);
    // The role is the service's: updraft-farm -> farm.
    const auto security = security_for(options.security, name.substr(name.find('-') + 1), options.security_host);
    const std::string profiles = resolve_profiles_file(options.qos);
    if (options.data_sharing_runs > 0 && security) {
      spdlog::warn("--data-sharing-runs: no data-sharing under DDS-Security (Fast DDS shares no memory with a secure "
                   "endpoint); the bulk samples go by UDP");
    }
    const auto plan_at = Steady::now();
    const ServiceLoad loaded = load(security ? 0 : options.data_sharing_runs);
    phases.plan_s = seconds_since(plan_at);
    const auto make = [&] {
      auto participant = std::make_unique<Participant>(domain, profiles, options.name.empty() ? name : options.name,
                                                       security ? &*security : nullptr);
      for (const auto& [type, bytes] : loaded.shared_types) participant->bound_type(type, bytes);
      return participant;
    };
    const int rc = with_participant_renewal(
        stop, make,
        [&](Participant& participant) {
          ServiceContext ctx{loaded.sweep_id, participant, stop,
                             options.name.empty() ? default_process_id() : options.name, participant.instance()};
          spdlog::info("{} {}: instance {}, {}, DDS domain {}{}", name, ctx.name, ctx.instance, loaded.what, domain,
                       security ? fmt::format(", secure as {}", security->identity_certificate) : "");
          return body(ctx);
        },
        [&] {
          auto policy = RenewalPolicy::from_environment();
          policy.kept_descriptors = options.kept_descriptors;
          return policy;
        }(),
        &phases);
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    spdlog::info("{}: stopped; CPU {:.2f} s user, {:.2f} s system; phases: exec to main {:.0f} ms, plan {:.0f} ms, "
                 "participant {:.0f} ms, service {:.3f} s, participant deleted in {:.0f} ms",
                 name, static_cast<double>(usage.ru_utime.tv_sec) + 1e-6 * static_cast<double>(usage.ru_utime.tv_usec),
                 static_cast<double>(usage.ru_stime.tv_sec) + 1e-6 * static_cast<double>(usage.ru_stime.tv_usec),
                 1e3 * phases.exec_to_main_s, 1e3 * phases.plan_s, 1e3 * phases.participant_s, phases.body_s,
                 1e3 * phases.delete_s);
    return rc;
  } catch (const InputError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

}  // namespace updraft::dds
