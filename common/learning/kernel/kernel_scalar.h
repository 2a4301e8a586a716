// A one-lane "vector": the kernel's operations on plain doubles (std::fma: a hardware
// instruction where the TU is built with FMA, else libm's correctly rounded one).
// No include guard: included by kernel translation units inside their own namespace.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

struct ScalarV {
  using T = double;
  static constexpr std::size_t kWidth = 1;
  static T load(const double* p) { return *p; }
  static void store(double* p, T v) { *p = v; }
  static T set1(double v) { return v; }
  static T add(T a, T b) { return a + b; }
  static T sub(T a, T b) { return a - b; }
  static T mul(T a, T b) { return a * b; }
  static T div(T a, T b) { return a / b; }
  // As the SIMD min/max instructions: the second operand unless the first is smaller (larger).
  static T min(T a, T b) { return a < b ? a : b; }
  static T max(T a, T b) { return a > b ? a : b; }
  static T fma(T a, T b, T c) { return std::fma(a, b, c); }
  static T pow2n(T t) {
    std::uint64_t bits;
    std::memcpy(&bits, &t, sizeof bits);
    bits = (bits - 0x4338000000000000ULL + 1023U) << 52U;
    double out;
    std::memcpy(&out, &bits, sizeof out);
    return out;
  }
};
