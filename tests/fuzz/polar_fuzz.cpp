// libFuzzer: the XFLR5 polar reader (and the finite wing made from what it read).
#include <cstddef>
#include <cstdint>
#include <string>

#include "physics/polar.h"
#include "util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto airfoil = updraft::physics::parse_polar_text(text, "fuzz.txt");
    (void)updraft::physics::finite_wing(airfoil, 15.0, 0.9);
  } catch (const updraft::InputError&) {
  }
  return 0;
}
