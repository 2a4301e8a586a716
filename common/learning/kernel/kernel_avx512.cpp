// The AVX-512 kernel (built with -mavx512f -mfma): 8 lanes per register.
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
namespace avx512 {

struct V {
  using T = __m512d;
  static constexpr std::size_t kWidth = 8;
  static T load(const double* p) { return _mm512_loadu_pd(p); }
  static void store(double* p, T v) { _mm512_storeu_pd(p, v); }
  static T set1(double v) { return _mm512_set1_pd(v); }
  static T add(T a, T b) { return _mm512_add_pd(a, b); }
  static T sub(T a, T b) { return _mm512_sub_pd(a, b); }
  static T mul(T a, T b) { return _mm512_mul_pd(a, b); }
  static T div(T a, T b) { return _mm512_div_pd(a, b); }
  static T min(T a, T b) { return _mm512_min_pd(a, b); }
  static T max(T a, T b) { return _mm512_max_pd(a, b); }
  static T fma(T a, T b, T c) { return _mm512_fmadd_pd(a, b, c); }
  static T pow2n(T t) {
    __m512i bits = _mm512_castpd_si512(t);
    bits = _mm512_add_epi64(_mm512_sub_epi64(bits, _mm512_set1_epi64(0x4338000000000000LL)), _mm512_set1_epi64(1023));
    return _mm512_castsi512_pd(_mm512_slli_epi64(bits, 52));
  }
};

#include "learning/kernel/kernel_impl.h"
}  // namespace avx512

const Table kAvx512{"avx512", 8, avx512::kernel_detail::train_all<avx512::V, 2>,
                    avx512::kernel_detail::evaluate_all<avx512::V, 2>, avx512::kernel_detail::tanh_one<avx512::V>};

}  // namespace updraft::learning::kernel
