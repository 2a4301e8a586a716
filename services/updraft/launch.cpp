#include "launch.h"

#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>

#include "dds/pubsub.h"
#include "dds/security.h"
#include "dds/service.h"
#include "experiment/config.h"
#include "experiment/output.h"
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
  bool is_farm = false;
  std::unique_ptr<Subprocess> process;
  RestartBudget budget;
  std::optional<Clock::time_point> restart_at;
  std::string role;  ///< as the sweep's progress names it: farm, atmosphere, glider, worker
  Clock::time_point started{};
};

std::string tail_of(const std::string& path, std::size_t lines) {
  std::ifstream in(path);
  std::vector<std::string> all;
  for (std::string line; std::getline(in, line);) all.push_back(line);
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) out += "  " + all[i] + "\n";
  return out;
}

void start(Child& c) {
  SpawnOptions o;
  o.output = SpawnOptions::Output::kLogFile;
  o.log_file = c.log;
  c.process = std::make_unique<Subprocess>(c.argv, o);
  c.restart_at.reset();
  c.started = Clock::now();
}

std::string describe_exit(int code) {
  return code > 128 ? fmt::format("signal {} ({})", code - 128, strsignal(code - 128)) : fmt::format("code {}", code);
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
  if (!options.security.empty() && !fs::exists(fs::path(options.security) / "identity_ca.pem")) {
    dds::pki_init(options.security, {});
    spdlog::info("made a PKI for this machine in {} (its CA keys in {}/ca)", options.security, options.security);
  }
  fs::create_directories(logs);
  const std::string bin = executable_dir();

  std::vector<Child> children;
  auto add = [&](const std::string& name, const std::string& exe, std::vector<std::string> extra) {
    Child c{name, {bin + "/" + exe}, logs + "/" + name + ".log", exe == "updraft-farm", nullptr,
            RestartBudget(options.restarts), std::nullopt, exe.substr(exe.find('-') + 1)};
    c.argv.insert(c.argv.end(), experiments.begin(), experiments.end());
    c.argv.insert(c.argv.end(), {"--domain", std::to_string(domain), "--qos", qos, "--name", name});
    if (!options.security.empty()) c.argv.insert(c.argv.end(), {"--security", options.security});
    c.argv.insert(c.argv.end(), extra.begin(), extra.end());
    fs::remove(c.log);
    children.push_back(std::move(c));
  };
  // The farm waits (up to 10 s) for the workers started here, so that all share the sweep.
  std::vector<std::string> farm_args{"--out", out_dir, "--await-workers", std::to_string(options.workers)};
  if (!options.plots) farm_args.push_back("--no-plots");
  if (per_experiment) farm_args.push_back("--folder-per-experiment");
  if (options.chunk > 0) farm_args.insert(farm_args.end(), {"--chunk", std::to_string(options.chunk)});
  add("farm", "updraft-farm", farm_args);
  for (unsigned i = 0; i < options.atmospheres; ++i) add(fmt::format("atmosphere-{}", i + 1), "updraft-atmosphere", {});
  for (unsigned i = 0; i < options.gliders; ++i) add(fmt::format("glider-{}", i + 1), "updraft-glider", {});
  for (unsigned i = 0; i < options.workers; ++i) {
    add(fmt::format("{}-w{}", spec.name(), i + 1), "updraft-worker", {"--lanes", std::to_string(options.lanes)});
  }

  // Progress comes from the farm over DDS, like any other tool would read it.
  const auto security = dds::security_for(options.security, "subscriber");
  dds::Participant participant(domain, qos, "updraft-run", security ? &*security : nullptr);
  std::mutex progress_mutex;
  sweep::SweepProgress latest;
  bool have_progress = false;
  const std::string sweep_id = dds::sweep_id_of(plan);
  dds::Reader<sweep::SweepProgress> progress(participant, [&](const sweep::SweepProgress& p, const auto&) {
    if (p.sweep_id() != sweep_id) return;
    std::lock_guard lock(progress_mutex);
    latest = p;
    have_progress = true;
  });

  for (auto& c : children) start(c);
  spdlog::info("sweep {}{}: farm, {} atmosphere(s), {} glider(s) and {} worker(s) on DDS domain {}; logs in {}",
               spec.name(), plan.size() > 1 ? fmt::format(" and {} more experiment(s), {} runs", plan.size() - 1, plan.total_runs()) : "",
               options.atmospheres, options.gliders, options.workers, domain, logs);

  ProgressBar bar("sweep " + spec.name());
  std::string waiting_for;
  UnseenChildWatch unseen;
  int result = -1;
  std::string failure;
  while (result < 0) {
    if (stop.wait_for(100ms)) {
      result = 130;
      break;
    }
    const auto now = Clock::now();
    for (auto& c : children) {
      if (c.restart_at) {
        if (now >= *c.restart_at) {
          std::ofstream(c.log, std::ios::app) << fmt::format("--- updraft run: restart {} of {}\n", c.budget.restarts(), c.name);
          start(c);
        }
        continue;
      }
      if (c.process->running()) continue;
      const int code = *c.process->exit_code();
      if (c.is_farm && (code == 0 || code == 3)) {  // done (3: done, with integrity errors)
        result = code;
        if (code == 3) failure = fmt::format("the farm found integrity errors:\n{}", tail_of(c.log, 8));
        break;
      }
      const auto d = c.budget.on_exit(code, now);
      bar.interrupt();
      if (d.restart) {
        spdlog::warn("{} exited with {}; {}", c.name, describe_exit(code), d.why);
        c.restart_at = d.at;
      } else {
        result = code == 0 ? 1 : code;
        failure = fmt::format("{} exited with {} and is not restarted: {}. Its last lines:\n{}", c.name, describe_exit(code),
                              d.why, tail_of(c.log, 8));
        break;
      }
    }
    std::lock_guard lock(progress_mutex);
    if (have_progress) {
      // A child that runs while the farm waits for its role (see UnseenChildWatch).
      std::optional<Clock::time_point> running_since;
      for (const auto& c : children) {
        if (c.role == latest.waiting_for() && c.process && !c.restart_at && c.process->running()) {
          running_since = running_since ? std::min(*running_since, c.started) : c.started;
        }
      }
      if (unseen.restart_now(latest.waiting_for(), running_since, now)) {
        bar.interrupt();
        for (auto& c : children) {
          if (c.role != latest.waiting_for() || !c.process || c.restart_at || !c.process->running()) continue;
          spdlog::warn("the farm has not seen the {} for 20 s, though {} runs: restarting it (a DDS match that never "
                       "completed)",
                       c.role, c.name);
          c.process->signal(SIGTERM);
        }
      }
    }
    if (have_progress && latest.waiting_for() != waiting_for) {
      waiting_for = latest.waiting_for();
      bar.interrupt();
      if (waiting_for.empty()) {
        spdlog::info("sweep {}: going on", spec.name());
      } else {
        spdlog::warn("sweep {}: waiting for the {} (none alive)", spec.name(), waiting_for);
      }
    }
    if (have_progress) {
      std::string extra = fmt::format(" workers {}", latest.workers_alive());
      if (!latest.waiting_for().empty()) extra += fmt::format(", waiting for the {}", latest.waiting_for());
      bar.update(latest.runs_done(), latest.runs_total(), extra);
    }
  }
  bar.finish();

  // Stop everything at once: SIGTERM to all, then SIGKILL what is left after 10 s.
  for (auto& c : children) {
    if (c.process) c.process->signal(SIGTERM);
  }
  const auto deadline = Clock::now() + 10s;
  for (auto& c : children) {
    if (!c.process) continue;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (c.process->wait(std::max(left, 0ms)) < 0) {
      spdlog::warn("{} did not stop; killing it", c.name);
      c.process->signal(SIGKILL);
      c.process->wait(10s);
    }
  }
  unsigned restarts = 0;
  for (const auto& c : children) restarts += c.budget.restarts();
  if (result == 0 && restarts == 0) {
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

}  // namespace updraft::cli
