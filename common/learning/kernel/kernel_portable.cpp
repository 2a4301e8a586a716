// The portable kernel: plain doubles, built for the baseline instruction set (no FMA
// instruction assumed: std::fma is then libm's, slower but giving the same bits).
// Standard headers first: the kernel headers are included inside a namespace below.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "learning/kernel/kernel_table.h"

namespace updraft::learning::kernel {
namespace portable {
#include "learning/kernel/kernel_scalar.h"
#include "learning/kernel/kernel_impl.h"
}  // namespace portable

const Table kPortable{"portable", 1, portable::kernel_detail::train_all<portable::ScalarV, 4>,
                      portable::kernel_detail::evaluate_all<portable::ScalarV, 4>,
                      portable::kernel_detail::tanh_one<portable::ScalarV>};

}  // namespace updraft::learning::kernel
