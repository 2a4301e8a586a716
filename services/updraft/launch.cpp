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

}  // namespace

int run_distributed(const RunOptions& options) {
  dds::StopSignal stop;
  const bool per_experiment = options.folder_per_experiment.value_or(options.experiments.size() > 1);
  const std::string out_dir =
      options.out_dir.empty() ? "out/" + experiment::load_experiment(options.experiments.front()).name() : options.out_dir;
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
  if (experiments.empty()) {
    spdlog::info("every experiment is swept already; results in {}", out_dir);
    return 0;
  }
  const auto plan = experiment::load_plan(experiments);
  const auto& spec = plan.variant(0);
  const int domain = dds::resolve_domain_id(options.domain);
  const std::string qos = dds::resolve_profiles_file(options.qos);
  const std::string logs = out_dir + ".logs";
  // Fast DDS shares no memory with a secure endpoint: under --secure everything goes by UDP.
  const bool data_sharing = options.data_sharing && options.security.empty();
  if (!options.security.empty() && !fs::exists(fs::path(options.security) / "identity_ca.pem")) {
    dds::pki_init(options.security, {});
    spdlog::info("made a PKI for this machine in {} (its CA keys in {}/ca)", options.security, options.security);
  }
  fs::create_directories(logs);
  const std::string bin = executable_dir();

  std::vector<Child> children;
  auto add = [&](const std::string& name, const std::string& exe, std::vector<std::string> extra) {
    Child c{name, {bin + "/" + exe}, logs + "/" + name + ".log", exe.substr(exe.find('-') + 1), nullptr};
    c.argv.insert(c.argv.end(), experiments.begin(), experiments.end());
    c.argv.insert(c.argv.end(), {"--domain", std::to_string(domain), "--qos", qos, "--name", name});
    if (!options.security.empty()) c.argv.insert(c.argv.end(), {"--security", options.security});
    c.argv.insert(c.argv.end(), extra.begin(), extra.end());
    fs::remove(c.log);
    children.push_back(std::move(c));
  };
  // The farm waits (up to 10 s) for the workers started here, so that all share the sweep.
  std::vector<std::string> farm_args{"--out", out_dir, "--await-workers", std::to_string(options.workers), "--progress-fd",
                                     std::to_string(kProgressFd)};
  if (!options.plots) farm_args.push_back("--no-plots");
  if (per_experiment) farm_args.push_back("--folder-per-experiment");
  if (options.chunk > 0) farm_args.insert(farm_args.end(), {"--chunk", std::to_string(options.chunk)});
  add("farm", "updraft-farm", farm_args);
  // The farm's orders have max(lanes, chunk rounded down to the lanes) runs: what the bulk
  // types are bounded to under data-sharing.
  std::vector<std::string> bulk_args;
  if (data_sharing) {
    const unsigned chunk = options.chunk > 0 ? options.chunk : farm::CoordinatorOptions{}.chunk;
    bulk_args = {"--data-sharing-runs", std::to_string(std::max(options.lanes, chunk))};
  }
  for (unsigned i = 0; i < options.atmospheres; ++i) add(fmt::format("atmosphere-{}", i + 1), "updraft-atmosphere", bulk_args);
  for (unsigned i = 0; i < options.gliders; ++i) add(fmt::format("glider-{}", i + 1), "updraft-glider", bulk_args);
  for (unsigned i = 0; i < options.workers; ++i) {
    auto args = bulk_args;
    args.insert(args.end(), {"--lanes", std::to_string(options.lanes)});
    add(fmt::format("{}-w{}", spec.name(), i + 1), "updraft-worker", args);
  }

  // Progress comes from the farm through a pipe (dds/progress_pipe.h says why not over DDS).
  dds::ProgressPipeReader progress;
  sweep::SweepProgress latest;
  bool have_progress = false;
  const std::string sweep_id = dds::sweep_id_of(plan);
  unsigned progress_of = 0;  // which start of the farm the reader's bytes come from
  std::string bytes;

  // The supervision is a state machine (util/supervisor.h): this loop only feeds it what
  // happened and carries out what it decides.
  std::vector<SupervisedChild> specs;
  for (const auto& c : children) specs.push_back({c.name, c.role, c.role == "farm"});
  SupervisorOptions supervision;
  supervision.restarts = options.restarts;
  Supervisor supervisor(specs, supervision);
  auto child = [&](const std::string& name) -> Child& {
    for (auto& c : children)
      if (c.name == name) return c;
    throw std::logic_error("no child " + name);
  };
  ProgressBar bar("sweep " + spec.name());
  int result = -1;
  std::string failure;
  std::vector<std::pair<std::string, int>> exits;  // started children that could not start
  auto carry_out = [&](const std::vector<Supervisor::Action>& actions) {
    for (const auto& a : actions) {
      switch (a.kind) {
        case Supervisor::Action::Kind::kStart: {
          Child& c = child(a.child);
          if (a.restart > 0) {
            bar.interrupt();
            spdlog::warn("{}: {}", c.name, a.why);
            std::ofstream(c.log, std::ios::app) << fmt::format("--- updraft run: {}\n", a.why);
          }
          try {
            start(c);
          } catch (const std::exception& e) {
            std::ofstream(c.log, std::ios::app) << e.what() << "\n";
            exits.emplace_back(c.name, 127);
          }
          break;
        }
        case Supervisor::Action::Kind::kSignal: {
          Child& c = child(a.child);
          if (a.why != "stopping") {
            bar.interrupt();
            spdlog::warn("{}", a.why);
          }
          if (c.process) c.process->signal(a.signal);
          break;
        }
        case Supervisor::Action::Kind::kLog:
          bar.interrupt();
          spdlog::warn("{}", a.why);
          break;
        case Supervisor::Action::Kind::kFinish:
          result = a.exit_code;
          if (a.exit_code == 3) failure = fmt::format("the farm found integrity errors:\n{}", tail_of(child("farm").log, 8));
          if (!supervisor.cause().empty())
            failure = fmt::format("{}. Its last lines:\n{}", a.why, tail_of(child(supervisor.cause()).log, 8));
          break;
      }
    }
  };
  carry_out(supervisor.start(Clock::now()));
  spdlog::info("sweep {}{}: farm, {} atmosphere(s), {} glider(s) and {} worker(s) on DDS domain {} (bulk samples by {}); "
               "logs in {}",
               spec.name(), plan.size() > 1 ? fmt::format(" and {} more experiment(s), {} runs", plan.size() - 1, plan.total_runs()) : "",
               options.atmospheres, options.gliders, options.workers, domain, data_sharing ? "data-sharing" : "UDP", logs);

  // Data-sharing segments of children that ended: a killed one leaves its own in /dev/shm,
  // removed once no other process maps them (a reader keeps a writer's pool mapped until it
  // drops the writer), within a second of that and at the end.
  std::set<int> ended;
  auto swept_at = Clock::now();
  const auto remove_segments_of_ended = [&] {
    for (auto it = ended.begin(); it != ended.end();) {
      for (const auto& name : dds::remove_stale_data_sharing_segments(*it)) {
        spdlog::debug("removed /dev/shm/{}, left by pid {}", name, *it);
      }
      // Kept while a live process still maps one of its segments.
      const bool left = !dds::data_sharing_segments_of(*it).empty();
      it = left ? std::next(it) : ended.erase(it);
    }
  };

  std::string waiting_for;
  bool interrupted = false;
  while (result < 0) {
    // 20 ms: how late a child's exit is seen, on the way out of every sweep.
    if (stop.wait_for(20ms) && !interrupted) {
      interrupted = true;
      carry_out(supervisor.stop(130, "interrupted", Clock::now()));
    }
    const auto now = Clock::now();
    for (auto& c : children) {
      if (!c.process || !supervisor.running(c.name) || c.process->running()) continue;
      const int code = *c.process->exit_code();
      if (data_sharing) ended.insert(c.process->pid());
      carry_out(supervisor.exited(c.name, code, now));
    }
    if (!ended.empty() && now - swept_at >= 1s) {
      swept_at = now;
      remove_segments_of_ended();
    }
    for (auto [name, code] : std::exchange(exits, {})) carry_out(supervisor.exited(name, code, now));
    carry_out(supervisor.tick(now));
    if (Child& farm = child("farm"); farm.process) {
      if (farm.starts != progress_of) {  // started again: a new pipe, and nothing said yet
        progress_of = farm.starts;
        progress.reset();
        have_progress = false;
      }
      bytes.clear();
      farm.process->read_report(bytes);
      const bool had_failed = !progress.failed().empty();
      progress.feed(bytes);
      if (!had_failed && !progress.failed().empty())
        spdlog::error("updraft run: the farm's progress pipe carried {}; supervising on exit codes alone", progress.failed());
      if (auto p = progress.take(); p && p->sweep_id() == sweep_id) {
        latest = std::move(*p);
        have_progress = true;
      }
    }
    if (!have_progress) continue;
    const sweep::SweepProgress& p = latest;
    // The farm says what it needs; the supervisor decides what to do about it.
    // (A farm that is down says nothing: its last sample is stale.)
    carry_out(supervisor.need(supervisor.running("farm") ? p.waiting_for() : std::string(), now));
    if (p.waiting_for() != waiting_for) {
      waiting_for = p.waiting_for();
      bar.interrupt();
      if (waiting_for.empty()) {
        spdlog::info("sweep {}: going on", spec.name());
      } else {
        spdlog::warn("sweep {}: waiting for the {} (none alive)", spec.name(), waiting_for);
      }
    }
    std::string extra = fmt::format(" workers {}", p.workers_alive());
    if (!p.waiting_for().empty()) extra += fmt::format(", waiting for the {}", p.waiting_for());
    bar.update(p.runs_done(), p.runs_total(), extra);
  }
  bar.finish();
  if (interrupted) result = 130;
  for (auto& c : children) {
    if (data_sharing && c.process) ended.insert(c.process->pid());
  }
  remove_segments_of_ended();

  const unsigned restarts = supervisor.restarts();
  if (result == 0 && restarts == 0 && !options.keep_logs) {
    fs::remove_all(logs);
    spdlog::info("sweep {} done; results in {}", spec.name(), out_dir);
  } else if (result == 0) {
    spdlog::info("sweep {} done after {} restart(s); results in {}; logs of the restarted children kept in {}", spec.name(),
                 restarts, out_dir, logs);
  } else if (result == 130) {
    spdlog::warn("interrupted; finished runs are kept in {} (run again to resume); logs in {}",
                 per_experiment ? out_dir + "/*.state" : out_dir + ".state", logs);
  } else {
    spdlog::error("{}logs in {}", failure, logs);
  }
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

[[maybe_unused]] const bool kRegistered = register_command({20, "run", add_run});

}  // namespace

}  // namespace updraft::cli
