#include "launch.h"

#include <fmt/format.h>
#include <signal.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "experiment/config.h"
#include "util/process.h"
#include "util/progress.h"
#include "util/shm.h"

namespace updraft::cli {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

struct Child {
  std::string name;
  std::string log;
  int pid = -1;
  bool exited = false;
  int code = 0;
};

std::string tail_of(const std::string& path, std::size_t lines) {
  std::ifstream in(path);
  std::vector<std::string> all;
  for (std::string line; std::getline(in, line);) all.push_back(line);
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i) out += "  " + all[i] + "\n";
  return out;
}

}  // namespace

int run_distributed(const RunOptions& options) {
  dds::StopSignal stop;
  const auto spec = experiment::load_experiment(options.experiment);
  const std::string out_dir = options.out_dir.empty() ? "out/" + spec.name() : options.out_dir;
  const int domain = dds::resolve_domain_id(options.domain);
  const std::string qos = dds::resolve_profiles_file(options.qos);
  const std::string logs = out_dir + ".logs";
  fs::create_directories(logs);
  const std::string bin = executable_dir();

  std::vector<std::string> common{options.experiment, "--domain", std::to_string(domain), "--qos", qos};
  std::vector<Child> children;
  auto start = [&](const std::string& name, const std::string& exe, std::vector<std::string> extra) {
    std::vector<std::string> argv{bin + "/" + exe};
    argv.insert(argv.end(), common.begin(), common.end());
    argv.insert(argv.end(), extra.begin(), extra.end());
    Child c{name, logs + "/" + name + ".log"};
    fs::remove(c.log);
    c.pid = spawn_process(argv, {c.log});
    children.push_back(c);
  };

  // Progress comes from the farm over DDS, like any other tool would read it.
  dds::Participant participant(domain, qos, "updraft-run");
  std::mutex progress_mutex;
  msg::SweepProgress latest;
  bool have_progress = false;
  const std::string sweep_id = dds::sweep_id_of(spec);
  dds::Reader<msg::SweepProgress> progress(participant, [&](const msg::SweepProgress& p, const auto&) {
    if (p.sweep_id() != sweep_id) return;
    std::lock_guard lock(progress_mutex);
    latest = p;
    have_progress = true;
  });

  std::vector<std::string> farm_args{"--out", out_dir};
  if (!options.plots) farm_args.push_back("--no-plots");
  start("farm", "updraft-farm", farm_args);
  start("atmosphere", "updraft-atmosphere", {});
  start("glider", "updraft-glider", {});
  for (unsigned i = 0; i < options.workers; ++i) {
    start(fmt::format("worker-{}", i + 1), "updraft-worker", {"--name", fmt::format("{}-w{}", spec.name(), i + 1)});
  }
  spdlog::info("sweep {}: farm, atmosphere, glider and {} workers on DDS domain {}; logs in {}", spec.name(),
               options.workers, domain, logs);

  ProgressBar bar("sweep " + spec.name());
  int result = -1;
  std::string failure;
  while (result < 0) {
    if (stop.wait_for(100ms)) {
      result = 130;
      break;
    }
    for (auto& c : children) {
      if (c.exited || !reap_process(c.pid, c.code)) continue;
      c.exited = true;
      if (c.name == "farm") {
        result = c.code;
        if (c.code != 0) failure = fmt::format("farm exited with {}:\n{}", c.code, tail_of(c.log, 8));
      } else {
        result = c.code == 0 ? 1 : c.code;
        failure = fmt::format("{} exited early with {}:\n{}", c.name, c.code, tail_of(c.log, 8));
      }
    }
    std::lock_guard lock(progress_mutex);
    if (have_progress) {
      bar.update(latest.runs_done(), latest.runs_total(), fmt::format(" workers {}", latest.workers_alive()));
    }
  }
  bar.finish();

  // Orderly stop: SIGTERM, then SIGKILL whatever is still there after 10 s.
  for (auto& c : children) {
    if (!c.exited) kill(c.pid, SIGTERM);
  }
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  bool any_killed = false;
  for (auto& c : children) {
    while (!c.exited && !reap_process(c.pid, c.code)) {
      if (std::chrono::steady_clock::now() > deadline) {
        spdlog::warn("{} did not stop; killing it", c.name);
        kill(c.pid, SIGKILL);
        c.code = wait_process(c.pid);
        break;
      }
      std::this_thread::sleep_for(20ms);
    }
    c.exited = true;
    if (c.code > 128) any_killed = true;
  }
  // A process that died by a signal leaves its shared-memory segments behind.
  if (any_killed) {
    if (const std::string fastdds = find_on_path("fastdds"); !fastdds.empty()) {
      wait_process(spawn_process({fastdds, "shm", "clean"}, {logs + "/shm-clean.log"}));
    } else {
      spdlog::warn("fastdds (fastdds-tools) not found; removing unused shared-memory files only");
    }
    remove_unused_fastdds_shm_files();
  }
  if (result == 0) {
    fs::remove_all(logs);
    spdlog::info("sweep {} done; results in {}", spec.name(), out_dir);
  } else if (result == 130) {
    spdlog::warn("interrupted; finished runs are kept in {}.state (run again to resume); logs in {}", out_dir, logs);
  } else {
    spdlog::error("{}logs in {}", failure, logs);
  }
  return result;
}

}  // namespace updraft::cli
