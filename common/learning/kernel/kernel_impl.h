// The lock-step kernel, written once for any vector type V. Each kernel_*.cpp includes this
// inside a namespace of its own, after defining V for its instruction set, so that the same
// operations in the same order run in every path (see lockstep.h for the arithmetic).
//
// V provides: T (register type), kWidth, load, store, set1, add, sub, mul, div, min, max,
// fma (fused), pow2n (2^n from t = n + 1.5 * 2^52).
//
// No include guard on purpose: included once per kernel translation unit.

#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "learning/kernel/kernel_table.h"

namespace kernel_detail {

// e^x = 2^n e^r, n = round(x log2(e)), r = x - n ln2 in two parts (fdlibm's split).
constexpr double kLog2e = 1.44269504088896338700e+00;
constexpr double kLn2Hi = 6.93147180369123816490e-01;
constexpr double kLn2Lo = 1.90821492927058770002e-10;
constexpr double kShifter = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
constexpr double kClamp = 40.0;                   // |2a| beyond it: tanh is +-1 to the last bit

/// 1/k! for k = 0 ... 13, each from the previous by one correctly rounded division.
struct Taylor {
  double c[14];
  constexpr Taylor() : c() {
    c[0] = 1.0;
    for (int k = 1; k < 14; ++k) c[k] = c[k - 1] / static_cast<double>(k);
  }
};
constexpr Taylor kTaylor{};

template <class V>
inline typename V::T tanh_v(typename V::T a) {
  using T = typename V::T;
  const T x = V::min(V::max(V::add(a, a), V::set1(-kClamp)), V::set1(kClamp));
  const T t = V::fma(x, V::set1(kLog2e), V::set1(kShifter));
  const T n = V::sub(t, V::set1(kShifter));
  T r = V::fma(n, V::set1(-kLn2Hi), x);
  r = V::fma(n, V::set1(-kLn2Lo), r);
  // Estrin's scheme: the polynomial in four levels of fused multiply-adds rather than a chain
  // of thirteen, so its latency does not hold up the next update.
  const auto c = [](int k) { return V::set1(kTaylor.c[k]); };
  const T r2 = V::mul(r, r);
  const T r4 = V::mul(r2, r2);
  const T r8 = V::mul(r4, r4);
  const T q0 = V::fma(c(1), r, c(0)), q1 = V::fma(c(3), r, c(2)), q2 = V::fma(c(5), r, c(4)), q3 = V::fma(c(7), r, c(6));
  const T q4 = V::fma(c(9), r, c(8)), q5 = V::fma(c(11), r, c(10)), q6 = V::fma(c(13), r, c(12));
  const T s0 = V::fma(q1, r2, q0), s1 = V::fma(q3, r2, q2), s2 = V::fma(q5, r2, q4);
  const T t0 = V::fma(s1, r4, s0), t1 = V::fma(q6, r4, s2);
  const T p = V::fma(t1, r8, t0);
  const T e = V::mul(p, V::pow2n(t));
  return V::sub(V::set1(1.0), V::div(V::set1(2.0), V::add(e, V::set1(1.0))));
}

/// a = b + ((p0 + p1) + (p2 + p3)), p_j the sum over the j-th quarter of the inputs
template <class V>
inline typename V::T activation(typename V::T bias, const typename V::T* p) {
  return V::add(bias, V::add(V::add(p[0], p[1]), V::add(p[2], p[3])));
}

template <int J>
using Partial = std::integral_constant<int, J>;

/// Calls body(i, j) for every input i to visit, j its quarter as a compile-time constant (so
/// the partial sum it feeds stays in a register); ascending within each quarter, the four
/// quarters interleaved (their sums are independent).
template <class Body>
__attribute__((always_inline)) inline void for_inputs(const kernel::Quarters& q, Body&& body) {
  if (q.dense) {
    // Every input, the quarters equal: plain strides, no index lists to read.
    const std::size_t n = q.count[0];
    for (std::size_t m = 0; m < n; ++m) {
      body(m, Partial<0>{});
      body(n + m, Partial<1>{});
      body(2 * n + m, Partial<2>{});
      body(3 * n + m, Partial<3>{});
    }
    return;
  }
  std::size_t common = q.count[0];
  for (int j = 1; j < 4; ++j) common = q.count[j] < common ? q.count[j] : common;
  for (std::size_t m = 0; m < common; ++m) {
    body(q.list[0][m], Partial<0>{});
    body(q.list[1][m], Partial<1>{});
    body(q.list[2][m], Partial<2>{});
    body(q.list[3][m], Partial<3>{});
  }
  for (std::size_t m = common; m < q.count[0]; ++m) body(q.list[0][m], Partial<0>{});
  for (std::size_t m = common; m < q.count[1]; ++m) body(q.list[1][m], Partial<1>{});
  for (std::size_t m = common; m < q.count[2]; ++m) body(q.list[2][m], Partial<2>{});
  for (std::size_t m = common; m < q.count[3]; ++m) body(q.list[3][m], Partial<3>{});
}

/// Trains lanes [lane0, lane0 + G * kWidth) of the block.
template <class V, int G>
void train_group(const double* x, const double* t, double* w, double* b, std::size_t lanes, std::size_t inputs,
                 std::size_t lane0, const std::uint32_t* order, std::size_t steps, double eta, const kernel::Quarters& visit) {
  using T = typename V::T;
  constexpr std::size_t W = V::kWidth;
  if (steps == 0) return;
  auto row = [&](std::size_t s, std::size_t i) { return x + (s * inputs + i) * lanes + lane0; };
  T bias[G];
  T p[G][4];
  for (int g = 0; g < G; ++g) bias[g] = V::load(b + lane0 + g * W);
  // The first sample's dot product; after that, each update pass computes the next one.
  for (int g = 0; g < G; ++g) {
    for (auto& q : p[g]) q = V::set1(0.0);
  }
  {
    const std::size_t s0 = order[0];
    for_inputs(visit, [&](std::size_t i, auto j) __attribute__((always_inline)) {
      for (int g = 0; g < G; ++g) p[g][j] = V::fma(V::load(w + i * lanes + lane0 + g * W), V::load(row(s0, i) + g * W), p[g][j]);
    });
  }
  const T one = V::set1(1.0);
  const T zero = V::set1(0.0);
  const T rate = V::set1(eta);
  for (std::size_t k = 0; k < steps; ++k) {
    const std::size_t s = order[k];
    T step[G];
    for (int g = 0; g < G; ++g) {
      const T y = tanh_v<V>(activation<V>(bias[g], p[g]));
      const T target = V::load(t + s * lanes + lane0 + g * W);
      step[g] = V::mul(V::mul(rate, V::sub(target, y)), V::fma(V::sub(zero, y), y, one));
      bias[g] = V::add(bias[g], step[g]);
      for (auto& q : p[g]) q = zero;
    }
    if (k + 1 < steps) {
      const std::size_t sn = order[k + 1];
      for_inputs(visit, [&](std::size_t i, auto j) __attribute__((always_inline)) {
        const double* xs = row(s, i);
        const double* xn = row(sn, i);
        double* wi = w + i * lanes + lane0;
        for (int g = 0; g < G; ++g) {
          const T updated = V::fma(step[g], V::load(xs + g * W), V::load(wi + g * W));
          V::store(wi + g * W, updated);
          p[g][j] = V::fma(updated, V::load(xn + g * W), p[g][j]);
        }
      });
    } else {
      for_inputs(visit, [&](std::size_t i, auto) __attribute__((always_inline)) {
        const double* xs = row(s, i);
        double* wi = w + i * lanes + lane0;
        for (int g = 0; g < G; ++g) V::store(wi + g * W, V::fma(step[g], V::load(xs + g * W), V::load(wi + g * W)));
      });
    }
  }
  for (int g = 0; g < G; ++g) V::store(b + lane0 + g * W, bias[g]);
}

template <class V, int G>
void evaluate_group(const double* x, const double* w, const double* b, std::size_t lanes, std::size_t inputs,
                    std::size_t samples, std::size_t lane0, double* y, const kernel::Quarters& visit) {
  using T = typename V::T;
  constexpr std::size_t W = V::kWidth;
  T bias[G];
  for (int g = 0; g < G; ++g) bias[g] = V::load(b + lane0 + g * W);
  for (std::size_t s = 0; s < samples; ++s) {
    T p[G][4];
    for (int g = 0; g < G; ++g) {
      for (auto& q : p[g]) q = V::set1(0.0);
    }
    for_inputs(visit, [&](std::size_t i, auto j) __attribute__((always_inline)) {
      const double* xs = x + (s * inputs + i) * lanes + lane0;
      for (int g = 0; g < G; ++g) p[g][j] = V::fma(V::load(w + i * lanes + lane0 + g * W), V::load(xs + g * W), p[g][j]);
    });
    for (int g = 0; g < G; ++g) V::store(y + s * lanes + lane0 + g * W, tanh_v<V>(activation<V>(bias[g], p[g])));
  }
}

/// Groups of G vectors, then single vectors for what is left.
template <class V, int G>
void train_all(const double* x, const double* t, double* w, double* b, std::size_t lanes, std::size_t inputs,
               std::size_t /*samples*/, const std::uint32_t* order, std::size_t steps, double eta,
               const kernel::Quarters& visit) {
  constexpr std::size_t W = V::kWidth;
  std::size_t lane = 0;
  for (; lane + G * W <= lanes; lane += G * W) train_group<V, G>(x, t, w, b, lanes, inputs, lane, order, steps, eta, visit);
  for (; lane + W <= lanes; lane += W) train_group<V, 1>(x, t, w, b, lanes, inputs, lane, order, steps, eta, visit);
}

template <class V, int G>
void evaluate_all(const double* x, const double* w, const double* b, std::size_t lanes, std::size_t inputs,
                  std::size_t samples, double* y, const kernel::Quarters& visit) {
  constexpr std::size_t W = V::kWidth;
  std::size_t lane = 0;
  for (; lane + G * W <= lanes; lane += G * W) evaluate_group<V, G>(x, w, b, lanes, inputs, samples, lane, y, visit);
  for (; lane + W <= lanes; lane += W) evaluate_group<V, 1>(x, w, b, lanes, inputs, samples, lane, y, visit);
}

template <class V>
double tanh_one(double a) {
  double out[V::kWidth];
  V::store(out, tanh_v<V>(V::set1(a)));
  return out[0];
}

}  // namespace kernel_detail
