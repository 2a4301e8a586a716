#pragma once
/// Fast DDS shared-memory files (/dev/shm/fastrtps_*, sem.fastrtps_*) outlive a process
/// killed by a signal. `fastdds shm clean` removes the zombie segments it can identify by
/// their lock files, but leaves port files whose lock file is already gone; this removes
/// every such file that no running process has mapped.

#include <cstddef>
#include <string>

namespace updraft {

/// Removes Fast DDS files in `dir` that no process maps; returns how many.
std::size_t remove_unused_fastdds_shm_files(const std::string& dir = "/dev/shm");

}  // namespace updraft
