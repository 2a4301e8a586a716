#pragma once
/// Lock-step training: the paper's tanh neuron and delta rule for many runs at once, the
/// runs as SIMD lanes (a weights block of inputs x lanes). One run's updates form a chain
/// (dot product -> tanh -> update -> next dot product) that cannot fill the vector units;
/// the runs of a sweep are independent, so running them side by side can.
///
/// Every path gives the same bytes for the same run, whatever its lane, its batch or the
/// host's instruction set, because each lane does exactly this, in this order:
///   a = b + ((p0 + p1) + (p2 + p3)),  p_j = fused-multiply-add chain over the inputs
///                                            i = j, j+4, j+8, ... (ascending), from 0
///   y = tanh_fixed(a)                  (below: the same operations in every path)
///   step = (eta * (t - y)) * fma(-y, y, 1)
///   w_i = fma(step, x_i, w_i),  b = b + step
/// with fused multiply-add everywhere (std::fma where the CPU has none: correctly rounded,
/// so the same result, only slower). The samples are visited in an order shared by all
/// lanes (drawn per epoch from the sweep's seed), so that the lanes read one block per step.

#include <cstddef>
#include <cstdint>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace updraft::learning {

/// Instruction sets with a kernel; all give identical results.
enum class Isa { kPortable, kScalarFma, kAvx2, kAvx512 };

const char* isa_name(Isa isa);  ///< "portable", "scalar-fma", "avx2", "avx512"
std::optional<Isa> isa_from_name(std::string_view name);
/// True when this CPU can run the kernel.
bool isa_supported(Isa isa);
/// The widest supported, unless UPDRAFT_ISA names another (throws when it names an
/// unknown or unsupported one).
Isa default_isa();
/// Doubles per vector register of the kernel (1, 1, 4, 8).
unsigned isa_width(Isa isa);

/// Storage on 64-byte boundaries, a cache line and an AVX-512 register: the kernels' rows of
/// lanes (a multiple of 8 doubles) then never straddle two lines, so that a block trains at
/// the same speed wherever the heap puts it. With std::allocator's 16 bytes, a change that
/// only moved the worker's allocations made its kernel 10 % slower; aligned, the paper's
/// sweep took 0.92 x the CPU in process and 0.93 x through the farm (docs/figures.md).
template <class T>
struct CacheAligned {
  using value_type = T;
  static constexpr std::size_t kAlign = 64;
  CacheAligned() = default;
  template <class U>
  CacheAligned(const CacheAligned<U>&) {}
  T* allocate(std::size_t n) {
    if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t{kAlign}));
  }
  // Unsized: clang declares the sized aligned delete only under -fsized-deallocation.
  void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t{kAlign}); }
  template <class U>
  bool operator==(const CacheAligned<U>&) const { return true; }
  template <class U>
  bool operator!=(const CacheAligned<U>&) const { return false; }
};
/// What the kernels read and write: blocks, weights, targets and outputs.
using LaneVector = std::vector<double, CacheAligned<double>>;

/// Values per (sample, input, lane), laid out [(sample * inputs + input) * lanes + lane]:
/// one sample's inputs for all lanes are contiguous rows.
struct LaneBlock {
  std::size_t lanes = 0;
  std::size_t inputs = 0;
  std::size_t samples = 0;
  LaneVector x;

  LaneBlock() = default;
  LaneBlock(std::size_t lanes_, std::size_t inputs_, std::size_t samples_)
      : lanes(lanes_), inputs(inputs_), samples(samples_), x(lanes_ * inputs_ * samples_, 0.0) {}
  /// Reshapes, keeping the storage (values are left as they are: the caller writes them all).
  void reshape(std::size_t lanes_, std::size_t inputs_, std::size_t samples_) {
    lanes = lanes_;
    inputs = inputs_;
    samples = samples_;
    x.resize(lanes_ * inputs_ * samples_);
  }
  double& at(std::size_t s, std::size_t i, std::size_t l) { return x[(s * inputs + i) * lanes + l]; }
  double at(std::size_t s, std::size_t i, std::size_t l) const { return x[(s * inputs + i) * lanes + l]; }
};

/// One neuron per lane: weight (input, lane) at [input * lanes + lane], bias per lane.
struct LaneNetwork {
  std::size_t lanes = 0;
  std::size_t inputs = 0;
  LaneVector w;
  LaneVector b;

  LaneNetwork() = default;
  LaneNetwork(std::size_t lanes_, std::size_t inputs_) : lanes(lanes_), inputs(inputs_), w(lanes_ * inputs_), b(lanes_) {}
  void reshape(std::size_t lanes_, std::size_t inputs_) {
    lanes = lanes_;
    inputs = inputs_;
    w.resize(lanes_ * inputs_);
    b.resize(lanes_);
  }
};

/// Trains every lane of `net` on `x` (standardised inputs) towards `t` (targets +-1,
/// [sample * lanes + lane]), online, visiting samples in `order` (epochs x samples indices,
/// epoch after epoch). `x.lanes` must be a multiple of isa_width(isa).
void train_lanes(Isa isa, const LaneBlock& x, const LaneVector& t, LaneNetwork& net,
                 const std::vector<std::uint32_t>& order, double learning_rate);

/// Outputs of every lane's neuron on its inputs: y[sample * lanes + lane].
void evaluate_lanes(Isa isa, const LaneBlock& x, const LaneNetwork& net, LaneVector& y);

/// tanh as every kernel computes it: 1 - 2 / (e^(2a) + 1), e^x by Cody-Waite reduction and a
/// degree-13 Taylor polynomial in Estrin's scheme, with fused multiply-adds. Within a few
/// 1e-16 of tanh (tested).
double tanh_fixed(double a);
/// One neuron's output with the kernels' arithmetic (the detector uses it, so that a live
/// detection is what the sweep's evaluation computed).
double neuron_output(const double* w, double b, const double* x, std::size_t inputs);

/// The shared visiting order: for each epoch a fresh Fisher-Yates permutation of the
/// samples from a generator seeded by `seed` alone; or, not `shuffled`, the samples in the
/// order they were drawn, every epoch.
std::vector<std::uint32_t> epoch_order(std::uint64_t seed, unsigned epochs, std::size_t samples, bool shuffled = true);

}  // namespace updraft::learning
