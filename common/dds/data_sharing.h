#pragma once
/// What Fast DDS's data-sharing leaves behind. A data-sharing writer's sample pool and a
/// reader's notification live in one shared-memory segment each, a file in /dev/shm that
/// Fast DDS removes when it deletes the entity; a process that is killed leaves its files
/// there. Whoever saw such a process end (updraft run's supervisor) removes them.

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace updraft::dds {

/// The low 16 bits of the pid of the process that made a data-sharing segment, from its
/// name. Fast DDS 2.9 names it "fast_datasharing_<GUID prefix>_<entity id>", the prefix as
/// 12 dotted hex octets whose 5th and 6th are the pid's low bits, little-endian
/// ("fast_datasharing_01.0f.78.fd.82.2a.01.0c.00.00.00.00_0.0.3.3" is pid 0x2a82 modulo
/// 65536); nullopt for any other name.
std::optional<std::uint16_t> data_sharing_segment_pid16(const std::string& name);

/// The data-sharing segments in `dir` whose names say process `pid` made them (its low 16
/// bits: data_sharing_segment_pid16).
std::vector<std::string> data_sharing_segments_of(int pid, const std::string& dir = "/dev/shm");

/// The names of the files in `dir` that a live process maps now (from /proc/*/maps).
std::set<std::string> mapped_files(const std::string& dir);

/// Removes the data-sharing segments in `dir` made by process `pid`, which has ended, that
/// no live process maps (so that one of another process with the same low pid bits, still
/// running, stays); returns the names removed.
std::vector<std::string> remove_stale_data_sharing_segments(int pid, const std::string& dir = "/dev/shm");

}  // namespace updraft::dds
