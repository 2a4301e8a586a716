#include "launch.h"
#include "command.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <utility>

#include "dds/data_sharing.h"
#include "dds/progress_pipe.h"
#include "dds/pubsub.h"
#include "dds/security.h"
#include "dds/service.h"
#include "pipeline/service.h"
#include "experiment/config.h"
#include "experiment/output.h"
#include "farm/coordinator.h"
#include "util/error.h"
#include "util/progress.h"
#include "util/subprocess.h"

namespace updraft::cli {
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

struct Child {
  std::string name;
  std::vector<std::string> argv;
  std::string log;
  std::string role;  ///< as the sweep's progress names it: farm, atmosphere, glider, worker
  std::unique_ptr<Subprocess> process;
  unsigned starts = 0;  ///< how many times it was started
};

std::string tail_of(const std::string& path, std::size_t lines) {
  std::ifstream in(path);
  std::vector<std::string> all;
  for (std::string line; std::getline(in, line);) all.push_back(line);
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) out += "  " + all[i] + "\n";
  return out;
}

// The descriptor on which the farm writes its progress for us (ProgressPipeWriter).
constexpr int kProgressFd = 3;

void start(Child& c) {
  SpawnOptions o;
  o.output = SpawnOptions::Output::kLogFile;
  o.log_file = c.log;
  if (c.role == "farm") o.report_fd = kProgressFd;
  c.process = std::make_unique<Subprocess>(c.argv, o);
  ++c.starts;
}

/// What a distributed sweep is set up with, before any child starts.
struct Setup {
  std::vector<std::string> experiments;  ///< those not yet swept
  bool per_experiment = false;
  std::string out_dir;
  std::string logs;  ///< <out>.logs
  int domain = 0;
  std::string qos;
  bool data_sharing = false;  ///< never under --secure: Fast DDS shares no memory with a secure endpoint
};

/// The experiments of `options` still to sweep: one already swept into its own folder is kept.
std::vector<std::string> experiments_to_sweep(const RunOptions& options, bool per_experiment, const std::string& out_dir) {
  std::vector<std::string> experiments;
  for (const auto& path : options.experiments) {
    const auto spec = experiment::load_experiment(path);
    const auto name = experiment::SweepPlan({spec}).name(0);
    if (per_experiment && experiment::finished_sweep(spec, out_dir + "/" + name)) {
      spdlog::info("{}: already swept into {}/{}, kept", path, out_dir, name);
      continue;
    }
    experiments.push_back(path);
  }
  return experiments;
}

/// The farm, the atmospheres, the gliders and the workers, with their arguments and logs.
std::vector<Child> make_children(const RunOptions& options, const Setup& setup, const std::string& sweep_name) {
  const std::string bin = executable_dir();
  std::vector<Child> children;
  auto add = [&](const std::string& name, const std::string& exe, std::vector<std::string> extra) {
    Child c{name, {bin + "/" + exe}, setup.logs + "/" + name + ".log", exe.substr(exe.find('-') + 1), nullptr};
    c.argv.insert(c.argv.end(), setup.experiments.begin(), setup.experiments.end());
    c.argv.insert(c.argv.end(), {"--domain", std::to_string(setup.domain), "--qos", setup.qos, "--name", name});
    if (!options.security.empty()) c.argv.insert(c.argv.end(), {"--security", options.security});
    c.argv.insert(c.argv.end(), extra.begin(), extra.end());
    fs::remove(c.log);
    children.push_back(std::move(c));
  };
  // The farm waits (up to 10 s) for the workers started here, so that all share the sweep.
  std::vector<std::string> farm_args{"--out", setup.out_dir, "--await-workers", std::to_string(options.workers), "--progress-fd",
                                     std::to_string(kProgressFd)};
  if (!options.plots) farm_args.push_back("--no-plots");
  if (setup.per_experiment) farm_args.push_back("--folder-per-experiment");
  if (options.chunk > 0) farm_args.insert(farm_args.end(), {"--chunk", std::to_string(options.chunk)});
  add("farm", "updraft-farm", farm_args);
  // The farm's orders have max(lanes, chunk rounded down to the lanes) runs: what the bulk
  // types are bounded to under data-sharing.
  std::vector<std::string> bulk_args;
  if (setup.data_sharing) {
    const unsigned chunk = options.chunk > 0 ? options.chunk : farm::CoordinatorOptions{}.chunk;
    bulk_args = {"--data-sharing-runs", std::to_string(std::max(options.lanes, chunk))};
  }
  for (unsigned i = 0; i < options.atmospheres; ++i) add(fmt::format("atmosphere-{}", i + 1), "updraft-atmosphere", bulk_args);
  for (unsigned i = 0; i < options.gliders; ++i) add(fmt::format("glider-{}", i + 1), "updraft-glider", bulk_args);
  for (unsigned i = 0; i < options.workers; ++i) {
    auto args = bulk_args;
    args.insert(args.end(), {"--lanes", std::to_string(options.lanes)});
    add(fmt::format("{}-w{}", sweep_name, i + 1), "updraft-worker", args);
  }
  return children;
}

/// The farm's progress, read from its pipe (dds/progress_pipe.h says why not over DDS), a
/// new pipe at each of its starts.
class FarmProgress {
 public:
  explicit FarmProgress(std::string sweep_id) : sweep_id_(std::move(sweep_id)) {}

  /// What the farm wrote since the last call; its latest progress of this sweep, or null
  /// while it has said none since its last start.
  const sweep::SweepProgress* poll(Child& farm) {
    if (farm.starts != progress_of_) {  // started again: a new pipe, and nothing said yet
      progress_of_ = farm.starts;
      reader_.reset();
      have_ = false;
    }
    bytes_.clear();
    farm.process->read_report(bytes_);
    const bool had_failed = !reader_.failed().empty();
    reader_.feed(bytes_);
    if (!had_failed && !reader_.failed().empty())
      spdlog::error("updraft run: the farm's progress pipe carried {}; supervising on exit codes alone", reader_.failed());
    if (auto p = reader_.take(); p && p->sweep_id() == sweep_id_) {
      latest_ = std::move(*p);
      have_ = true;
    }
    return have_ ? &latest_ : nullptr;
  }

 private:
  const std::string sweep_id_;
  dds::ProgressPipeReader reader_;
  sweep::SweepProgress latest_;
  bool have_ = false;
  unsigned progress_of_ = 0;  // which start of the farm the reader's bytes come from
  std::string bytes_;
};

/// Data-sharing segments of children that ended: a killed one leaves its own in /dev/shm,
/// removed once no other process maps them (a reader keeps a writer's pool mapped until it
/// drops the writer), within a second of that and at the end.
class EndedSegments {
 public:
  void ended(int pid) { ended_.insert(pid); }
  void remove_if_due(Clock::time_point now) {
    if (ended_.empty() || now - swept_at_ < 1s) return;
    swept_at_ = now;
    remove();
  }
  void remove() {
    for (auto it = ended_.begin(); it != ended_.end();) {
      for (const auto& name : dds::remove_stale_data_sharing_segments(*it)) {
        spdlog::debug("removed /dev/shm/{}, left by pid {}", name, *it);
      }
      // Kept while a live process still maps one of its segments.
      const bool left = !dds::data_sharing_segments_of(*it).empty();
      it = left ? std::next(it) : ended_.erase(it);
    }
  }

 private:
  std::set<int> ended_;
  Clock::time_point swept_at_ = Clock::now();
};

/// The children and their supervisor (util/supervisor.h): the supervision is a state
/// machine; this only feeds it what happened and carries out what it decides.
class Launch {
 public:
  Launch(std::vector<Child> children, const RunOptions& options, const std::string& sweep_name)
      : children_(std::move(children)), supervisor_(specs(children_), supervision(options)), bar_("sweep " + sweep_name) {}

  Supervisor& supervisor() { return supervisor_; }
  ProgressBar& bar() { return bar_; }
  std::vector<Child>& children() { return children_; }
  /// The sweep's exit code once the supervisor has finished, else -1; and why it failed.
  int result() const { return result_; }
  const std::string& failure() const { return failure_; }

  Child& child(const std::string& name) {
    for (auto& c : children_)
      if (c.name == name) return c;
    throw std::logic_error("no child " + name);
  }

  void carry_out(const std::vector<Supervisor::Action>& actions) {
    for (const auto& a : actions) carry_out(a);
  }

  /// Tells the supervisor of every child that exited (and of each that could not start).
  void report_exits(Clock::time_point now, EndedSegments* segments) {
    for (auto& c : children_) {
      if (!c.process || !supervisor_.running(c.name) || c.process->running()) continue;
      const int code = *c.process->exit_code();
      if (segments) segments->ended(c.process->pid());
      carry_out(supervisor_.exited(c.name, code, now));
    }
    for (auto [name, code] : std::exchange(could_not_start_, {})) carry_out(supervisor_.exited(name, code, now));
  }

 private:
  static std::vector<SupervisedChild> specs(const std::vector<Child>& children) {
    std::vector<SupervisedChild> out;
    for (const auto& c : children) out.push_back({c.name, c.role, c.role == "farm"});
    return out;
  }
  static SupervisorOptions supervision(const RunOptions& options) {
    SupervisorOptions s;
    s.restarts = options.restarts;
    return s;
  }

  void carry_out(const Supervisor::Action& a) {
    switch (a.kind) {
      case Supervisor::Action::Kind::kStart: {
        Child& c = child(a.child);
        if (a.restart > 0) {
          bar_.interrupt();
          spdlog::warn("{}: {}", c.name, a.why);
          std::ofstream(c.log, std::ios::app) << fmt::format("--- updraft run: {}\n", a.why);
        }
        try {
          start(c);
        } catch (const std::exception& e) {
          std::ofstream(c.log, std::ios::app) << e.what() << "\n";
          could_not_start_.emplace_back(c.name, 127);
        }
        break;
      }
      case Supervisor::Action::Kind::kSignal: {
        Child& c = child(a.child);
        if (a.why != "stopping") {
          bar_.interrupt();
          spdlog::warn("{}", a.why);
        }
        if (c.process) c.process->signal(a.signal);
        break;
      }
      case Supervisor::Action::Kind::kLog:
        bar_.interrupt();
        spdlog::warn("{}", a.why);
        break;
      case Supervisor::Action::Kind::kFinish:
        result_ = a.exit_code;
        if (a.exit_code == 3) failure_ = fmt::format("the farm found integrity errors:\n{}", tail_of(child("farm").log, 8));
        if (!supervisor_.cause().empty())
          failure_ = fmt::format("{}. Its last lines:\n{}", a.why, tail_of(child(supervisor_.cause()).log, 8));
        break;
    }
  }

  std::vector<Child> children_;
  Supervisor supervisor_;
  ProgressBar bar_;
  int result_ = -1;
  std::string failure_;
  std::vector<std::pair<std::string, int>> could_not_start_;
};

/// The last words of a sweep: where its results, state and logs are; removes the logs of a
/// clean one (unless kept).
void report_end(int result, const Launch& launch, const RunOptions& options, const Setup& setup, const std::string& name,
                unsigned restarts) {
  if (result == 0 && restarts == 0 && !options.keep_logs) {
    fs::remove_all(setup.logs);
    spdlog::info("sweep {} done; results in {}", name, setup.out_dir);
  } else if (result == 0) {
    spdlog::info("sweep {} done after {} restart(s); results in {}; logs of the restarted children kept in {}", name, restarts,
                 setup.out_dir, setup.logs);
  } else if (result == 130) {
    spdlog::warn("interrupted; finished runs are kept in {} (run again to resume); logs in {}",
                 setup.per_experiment ? setup.out_dir + "/*.state" : setup.out_dir + ".state", setup.logs);
  } else {
    spdlog::error("{}logs in {}", launch.failure(), setup.logs);
  }
}

}  // namespace

int run_distributed(const RunOptions& options) {
  dds::StopSignal stop;
  Setup setup;
  setup.per_experiment = options.folder_per_experiment.value_or(options.experiments.size() > 1);
  setup.out_dir =
      options.out_dir.empty() ? "out/" + experiment::load_experiment(options.experiments.front()).name() : options.out_dir;
  setup.experiments = experiments_to_sweep(options, setup.per_experiment, setup.out_dir);
  if (setup.experiments.empty()) {
    spdlog::info("every experiment is swept already; results in {}", setup.out_dir);
    return 0;
  }
  const auto plan = experiment::load_plan(setup.experiments);
  const auto& spec = plan.variant(0);
  setup.domain = dds::resolve_domain_id(options.domain);
  setup.qos = dds::resolve_profiles_file(options.qos);
  setup.logs = setup.out_dir + ".logs";
  setup.data_sharing = options.data_sharing && options.security.empty();
  if (!options.security.empty() && !fs::exists(fs::path(options.security) / "identity_ca.pem")) {
    dds::pki_init(options.security, {});
    spdlog::info("made a PKI for this machine in {} (its CA keys in {}/ca)", options.security, options.security);
  }
  fs::create_directories(setup.logs);

  Launch launch(make_children(options, setup, spec.name()), options, spec.name());
  Supervisor& supervisor = launch.supervisor();
  FarmProgress progress(pipeline::sweep_id_of(plan));
  EndedSegments segments;
  launch.carry_out(supervisor.start(Clock::now()));
  spdlog::info("sweep {}{}: farm, {} atmosphere(s), {} glider(s) and {} worker(s) on DDS domain {} (bulk samples by {}); "
               "logs in {}",
               spec.name(), plan.size() > 1 ? fmt::format(" and {} more experiment(s), {} runs", plan.size() - 1, plan.total_runs()) : "",
               options.atmospheres, options.gliders, options.workers, setup.domain, setup.data_sharing ? "data-sharing" : "UDP",
               setup.logs);

  std::string waiting_for;
  bool interrupted = false;
  while (launch.result() < 0) {
    // 20 ms: how late a child's exit is seen, on the way out of every sweep.
    if (stop.wait_for(20ms) && !interrupted) {
      interrupted = true;
      launch.carry_out(supervisor.stop(130, "interrupted", Clock::now()));
    }
    const auto now = Clock::now();
    launch.report_exits(now, setup.data_sharing ? &segments : nullptr);
    segments.remove_if_due(now);
    launch.carry_out(supervisor.tick(now));
    Child& farm = launch.child("farm");
    const sweep::SweepProgress* p = farm.process ? progress.poll(farm) : nullptr;
    if (!p) continue;
    // The farm says what it needs; the supervisor decides what to do about it.
    // (A farm that is down says nothing: its last sample is stale.)
    launch.carry_out(supervisor.need(supervisor.running("farm") ? p->waiting_for() : std::string(), now));
    if (p->waiting_for() != waiting_for) {
      waiting_for = p->waiting_for();
      launch.bar().interrupt();
      if (waiting_for.empty()) {
        spdlog::info("sweep {}: going on", spec.name());
      } else {
        spdlog::warn("sweep {}: waiting for the {} (none alive)", spec.name(), waiting_for);
      }
    }
    std::string extra = fmt::format(" workers {}", p->workers_alive());
    if (!p->waiting_for().empty()) extra += fmt::format(", waiting for the {}", p->waiting_for());
    launch.bar().update(p->runs_done(), p->runs_total(), extra);
  }
  launch.bar().finish();
  const int result = interrupted ? 130 : launch.result();
  for (auto& c : launch.children())
    if (setup.data_sharing && c.process) segments.ended(c.process->pid());
  segments.remove();
  report_end(result, launch, options, setup, spec.name(), supervisor.restarts());
  return result;
}

namespace {

CommandRun add_run(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  options->experiments = {kDefaultExperiment};
  auto no_plots = std::make_shared<bool>(false);
  auto max_restarts = std::make_shared<unsigned>(options->restarts.max_restarts_per_minute);
  auto* c = app.add_subcommand("run", "run the sweep as separate DDS processes on this machine");
  c->add_option("experiment", options->experiments,
                "experiment file (Protobuf text format); several are swept together, sharded as one sweep, each into "
                "<out>/<file stem>")
      ->capture_default_str();
  c->add_option("--workers", options->workers, "worker processes kept alive")->capture_default_str()->check(CLI::Range(1u, 256u));
  c->add_option("--gliders", options->gliders, "glider processes")->capture_default_str()->check(CLI::Range(1u, 64u));
  c->add_option("--atmospheres", options->atmospheres, "atmosphere processes")->capture_default_str()->check(CLI::Range(1u, 64u));
  c->add_option("--lanes", options->lanes, "runs each worker trains together")->capture_default_str()->check(CLI::Range(1u, 4096u));
  c->add_option("--chunk", options->chunk, "runs per work order (default: the farm's)")->check(CLI::Range(1u, 65536u));
  c->add_option("--max-restarts", *max_restarts, "restarts of one child per minute before giving up")
      ->capture_default_str()
      ->check(CLI::Range(0u, 1000u));
  c->add_option("--out", options->out_dir, "output folder (default out/<first experiment's name>)");
  add_dds_options(*c, options->domain, options->qos);
  c->add_flag("--no-plots", *no_plots, "skip the PNG plots");
  c->add_flag("--data-sharing,!--no-data-sharing", options->data_sharing,
              "air and flight-state batches through shared memory (Fast DDS data-sharing) rather than UDP (never under "
              "--secure; a child killed mid-sweep may take a peer down with it, which is then restarted)");
  c->add_flag("--keep-logs", options->keep_logs, "keep <out>.logs after a clean sweep too (CPU and phases per process)");
  c->add_option("--secure", options->security,
                "run every process under DDS-Security with the PKI in this folder (default <out>.pki, made if missing)")
      ->expected(0, 1);
  return [options, no_plots, max_restarts, c]() -> int {
    if (c->count("--secure") > 0 && options->security.empty()) {
      const auto first = experiment::load_experiment(options->experiments.front());
      options->security = (options->out_dir.empty() ? default_out_dir(first.name()) : options->out_dir) + ".pki";
    }
    options->plots = !*no_plots;
    options->restarts.max_restarts_per_minute = *max_restarts;
    dds::exit_fast(run_distributed(*options));  // its children are gone by then
  };
}

[[maybe_unused]] const bool kRunRegistered = register_command({20, "run", add_run});

}  // namespace

}  // namespace updraft::cli
