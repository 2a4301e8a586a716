#pragma once
/// What the process tests of sweeps share: the in-process reference they compare with,
/// the processes they look for, and the check that a distributed sweep gave the bytes of
/// the in-process one, shared over workers.

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "support/subprocess.h"

namespace updraft::test {

/// results.pb of `experiment` swept in process into `dir` (swept once: a later call with
/// the same `dir` reads what is there). A failed sweep is a test failure and gives "".
std::string in_process_results(const std::string& experiment, const std::string& dir);

/// The command line of a process, its arguments joined by spaces.
std::string cmdline_of(int pid);
/// The running (not zombie) children of `parent` whose command line contains `needle`.
std::vector<int> children_of(int parent, const std::string& needle = "");
/// Fast DDS's shared-memory files now in /dev/shm: the shared-memory transport's and
/// data-sharing's (a test must leave none behind).
std::set<std::string> shm_files();

/// A distributed sweep's folder holds the in-process bytes, and between `min_workers` and
/// `max_workers` worker processes' results counted (report.md says how many).
::testing::AssertionResult swept_like_in_process(const std::string& out_dir, const std::string& reference,
                                                 int min_workers, int max_workers);

}  // namespace updraft::test
