#pragma once
/// The wall clock as recorders stamp it: nanoseconds since the Unix epoch (MCAP's log time,
/// Foxglove's message time).

#include <chrono>
#include <cstdint>

namespace updraft::util {

inline std::uint64_t unix_time_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

}  // namespace updraft::util
