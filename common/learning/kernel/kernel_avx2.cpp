// The AVX2 kernel (built with -mavx2 -mfma): 4 lanes per register.
#include <immintrin.h>

// Standard headers first: the kernel headers are included inside a namespace below.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "learning/kernel/kernel_table.h"

namespace updraft::learning::kernel {
namespace avx2 {

struct V {
  using T = __m256d;
  static constexpr std::size_t kWidth = 4;
  static T load(const double* p) { return _mm256_loadu_pd(p); }
  static void store(double* p, T v) { _mm256_storeu_pd(p, v); }
  static T set1(double v) { return _mm256_set1_pd(v); }
  static T add(T a, T b) { return _mm256_add_pd(a, b); }
  static T sub(T a, T b) { return _mm256_sub_pd(a, b); }
  static T mul(T a, T b) { return _mm256_mul_pd(a, b); }
  static T div(T a, T b) { return _mm256_div_pd(a, b); }
  static T min(T a, T b) { return _mm256_min_pd(a, b); }
  static T max(T a, T b) { return _mm256_max_pd(a, b); }
  static T fma(T a, T b, T c) { return _mm256_fmadd_pd(a, b, c); }
  static T pow2n(T t) {
    __m256i bits = _mm256_castpd_si256(t);
    bits = _mm256_add_epi64(_mm256_sub_epi64(bits, _mm256_set1_epi64x(0x4338000000000000LL)), _mm256_set1_epi64x(1023));
    return _mm256_castsi256_pd(_mm256_slli_epi64(bits, 52));
  }
};

#include "learning/kernel/kernel_impl.h"
}  // namespace avx2

const Table kAvx2{"avx2", 4, avx2::kernel_detail::train_all<avx2::V, 2>, avx2::kernel_detail::evaluate_all<avx2::V, 2>,
                  avx2::kernel_detail::tanh_one<avx2::V>};

}  // namespace updraft::learning::kernel
