#pragma once
/// Where the process tests find what they run: the built programs and the presets.

#include <string>

namespace updraft::test {

inline const std::string kBin = UPDRAFT_BIN_DIR;
inline const std::string kQuick = UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto";

}  // namespace updraft::test
