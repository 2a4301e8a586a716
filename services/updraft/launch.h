#pragma once
/// `updraft run`: the whole distributed sweep on this machine, as child processes talking
/// over DDS, supervised: a child that exits is restarted (same name, new instance) with a
/// back-off and a bound on restarts per minute; the farm resumes from its run log. Progress
/// is read from the farm's topic; Ctrl-C stops everything at once.

#include <optional>
#include <string>
#include <vector>

#include "experiment/run.h"
#include "util/supervisor.h"

namespace updraft::cli {

struct RunOptions {
  std::vector<std::string> experiments;  ///< one sweep of them all (experiment/plan.h)
  /// Each experiment into <out>/<file stem>/ (default: so when there are several); an
  /// experiment whose folder already holds its results is not swept again.
  std::optional<bool> folder_per_experiment;
  std::string out_dir;
  unsigned workers = 2;
  unsigned gliders = 1;
  unsigned atmospheres = 1;
  unsigned lanes = experiment::kDefaultLanes;
  unsigned chunk = 0;  ///< 0: the farm's default
  std::optional<int> domain;
  std::string qos;
  bool plots = true;
  /// Keep <out>.logs after a clean sweep too (each child ends its log with its CPU time and
  /// the phases of its life: what scripts/bench-farm reports per stage).
  bool keep_logs = false;
  /// PKI folder: every process runs under DDS-Security (made here first if it holds no
  /// PKI yet, for this machine only).
  std::string security;
  /// Air and flight-state batches go by Fast DDS data-sharing (shared memory) rather than
  /// UDP between the processes started here; never under --secure. Off by default: under
  /// Fast DDS 2.9.1 a process killed while it notifies a peer leaves an interprocess mutex
  /// locked, and the peer aborts (README, "Data-sharing on one host").
  bool data_sharing = false;
  RestartPolicy restarts;
};

/// Returns the process exit code: 0 done, 130 interrupted, 3 integrity errors, else the
/// code of the child whose restarts ran out.
int run_distributed(const RunOptions& options);

}  // namespace updraft::cli
