// libFuzzer: the IGC reader, and the reading, track and climbs made from what it read.
#include <cstddef>
#include <cstdint>
#include <string>

#include "flightlog/igc.h"
#include "flightlog/reading.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto flight = updraft::flightlog::parse_igc(text, "fuzz.igc");
    const auto track = updraft::flightlog::read_flight(flight).track;
    (void)updraft::flightlog::find_climbs(track);
  } catch (const updraft::InputError&) {
  }
  return 0;
}
