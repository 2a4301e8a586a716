// libFuzzer: the experiment parser. Any input gives an experiment or an InputError; any
// other exception, a crash or a sanitizer report is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "experiment/config.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)updraft::experiment::parse_experiment(text, "fuzz.textproto", UPDRAFT_SOURCE_DIR "/deploy/experiments");
  } catch (const updraft::InputError&) {
  }
  return 0;
}
