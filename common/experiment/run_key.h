#pragma once
/// The identity of one repeated run of a sweep: (alpha index, run index). Every random
/// number of the run derives from it and the sweep seed alone.

#include <cstddef>
#include <cstdint>

namespace updraft::experiment {

struct RunKey {
  std::size_t alpha_index = 0;
  std::uint32_t run_index = 0;

  bool operator==(const RunKey& o) const { return alpha_index == o.alpha_index && run_index == o.run_index; }
  bool operator<(const RunKey& o) const {
    return alpha_index != o.alpha_index ? alpha_index < o.alpha_index : run_index < o.run_index;
  }
};

}  // namespace updraft::experiment
