// The scalar kernel on a CPU with FMA (built with -mfma): the per-run loop of one lane at a
// time, the reference the SIMD kernels are measured against.
// Standard headers first: the kernel headers are included inside a namespace below.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "learning/kernel/kernel_table.h"

namespace updraft::learning::kernel {
namespace scalar_fma {
#include "learning/kernel/kernel_scalar.h"
#include "learning/kernel/kernel_impl.h"
}  // namespace scalar_fma

const Table kScalarFma{"scalar-fma", 1, scalar_fma::kernel_detail::train_all<scalar_fma::ScalarV, 1>,
                       scalar_fma::kernel_detail::evaluate_all<scalar_fma::ScalarV, 1>,
                       scalar_fma::kernel_detail::tanh_one<scalar_fma::ScalarV>};

}  // namespace updraft::learning::kernel
