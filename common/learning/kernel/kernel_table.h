#pragma once
/// The entry points every lock-step kernel translation unit exports (lockstep.cpp picks one
/// at run time by what the CPU supports).

#include <cstddef>
#include <cstdint>

namespace updraft::learning::kernel {

/// The inputs a dot product visits, in the four quarters of the input range its four
/// partial sums run over (input i is in quarter i / ceil(inputs / 4)), each ascending.
struct Quarters {
  const std::uint32_t* list[4];
  std::size_t count[4];
  /// All inputs, four equal quarters: list[j][m] = j * count[0] + m (the lists are not read).
  bool dense = false;
};

struct Table {
  const char* name;
  unsigned width;
  void (*train)(const double* x, const double* t, double* w, double* b, std::size_t lanes, std::size_t inputs,
                std::size_t samples, const std::uint32_t* order, std::size_t steps, double eta, const Quarters& visit);
  void (*evaluate)(const double* x, const double* w, const double* b, std::size_t lanes, std::size_t inputs,
                   std::size_t samples, double* y, const Quarters& visit);
  double (*tanh)(double a);
};

extern const Table kPortable;
extern const Table kScalarFma;
extern const Table kAvx2;
extern const Table kAvx512;

}  // namespace updraft::learning::kernel
