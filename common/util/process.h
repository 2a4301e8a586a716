#pragma once
/// Child processes for the launcher and the plotting step: spawned with signals unblocked
/// (our services block SIGINT/SIGTERM in every thread and children would inherit that).

#include <string>
#include <vector>

namespace updraft {

struct SpawnOptions {
  std::string log_file;  ///< stdout and stderr go here (appended); empty = inherit
};

/// Starts argv (argv[0] a path); throws std::runtime_error on failure.
int spawn_process(const std::vector<std::string>& argv, const SpawnOptions& options = {});

/// Non-blocking: true when `pid` has ended; `exit_code` = status, or 128 + signal.
bool reap_process(int pid, int& exit_code);

/// Blocking wait; returns the exit code (128 + signal when killed), -1 on error.
int wait_process(int pid);

/// Directory of the running executable.
std::string executable_dir();

/// Full path of `name` found on PATH, or empty.
std::string find_on_path(const std::string& name);

}  // namespace updraft
