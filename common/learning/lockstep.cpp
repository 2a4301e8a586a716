#include "learning/lockstep.h"

#include <fmt/format.h>

#include <cstdlib>
#include <algorithm>
#include <numeric>
#include <stdexcept>

#include "learning/kernel/kernel_table.h"
#include "util/rng.h"

namespace updraft::learning {
namespace {

const kernel::Table& table(Isa isa) {
  switch (isa) {
    case Isa::kPortable: return kernel::kPortable;
    case Isa::kScalarFma: return kernel::kScalarFma;
    case Isa::kAvx2: return kernel::kAvx2;
    case Isa::kAvx512: return kernel::kAvx512;
  }
  throw std::invalid_argument("unknown instruction set");
}

const kernel::Table& checked(Isa isa, std::size_t lanes) {
  if (!isa_supported(isa)) throw std::runtime_error(fmt::format("this CPU cannot run the {} kernel", isa_name(isa)));
  const auto& t = table(isa);
  if (lanes % t.width != 0) {
    throw std::invalid_argument(fmt::format("{} lanes are not a multiple of the {} kernel's {}", lanes, t.name, t.width));
  }
  return t;
}

/// Quarter lists of the inputs to visit: all of them, or only those not zero in some sample
/// and lane. Leaving out an input that is +-0 everywhere changes no bit: its products are
/// +-0, a partial sum never is -0 (it starts at +0, and a sum that cancels exactly rounds
/// to +0), so adding them changes nothing, and fma(step, +-0, w) is w for any w but -0,
/// which a weight never is for the same reason (a zero weight is written out as +0).
struct Visit {
  std::vector<std::uint32_t> lists[4];
  bool dense = false;
  kernel::Quarters quarters() const {
    kernel::Quarters q{};
    for (int j = 0; j < 4; ++j) {
      q.list[j] = lists[j].data();
      q.count[j] = lists[j].size();
    }
    q.dense = dense;
    return q;
  }
};

Visit visit_of(const LaneBlock& x, bool active_only) {
  Visit v;
  const std::size_t quarter = (x.inputs + 3) / 4;
  std::vector<bool> active(x.inputs, !active_only);
  if (active_only) {
    for (std::size_t s = 0; s < x.samples; ++s) {
      for (std::size_t i = 0; i < x.inputs; ++i) {
        if (active[i]) continue;
        const double* row = &x.x[(s * x.inputs + i) * x.lanes];
        for (std::size_t l = 0; l < x.lanes && !active[i]; ++l) active[i] = row[l] != 0.0;
      }
    }
  }
  for (std::size_t i = 0; i < x.inputs; ++i) {
    if (active[i]) v.lists[i / quarter].push_back(static_cast<std::uint32_t>(i));
  }
  v.dense = x.inputs % 4 == 0 && std::all_of(active.begin(), active.end(), [](bool a) { return a; });
  return v;
}

}  // namespace

const char* isa_name(Isa isa) { return table(isa).name; }

std::optional<Isa> isa_from_name(std::string_view name) {
  for (Isa i : {Isa::kPortable, Isa::kScalarFma, Isa::kAvx2, Isa::kAvx512}) {
    if (name == isa_name(i)) return i;
  }
  return std::nullopt;
}

bool isa_supported(Isa isa) {
  switch (isa) {
    case Isa::kPortable: return true;
    case Isa::kScalarFma: return __builtin_cpu_supports("fma");
    case Isa::kAvx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case Isa::kAvx512: return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
  }
  return false;
}

Isa default_isa() {
  if (const char* forced = std::getenv("UPDRAFT_ISA"); forced && *forced) {
    const auto isa = isa_from_name(forced);
    if (!isa) throw std::invalid_argument(fmt::format("UPDRAFT_ISA={}: not one of portable, scalar-fma, avx2, avx512", forced));
    if (!isa_supported(*isa)) throw std::invalid_argument(fmt::format("UPDRAFT_ISA={}: this CPU cannot run it", forced));
    return *isa;
  }
  for (Isa i : {Isa::kAvx512, Isa::kAvx2, Isa::kScalarFma}) {
    if (isa_supported(i)) return i;
  }
  return Isa::kPortable;
}

unsigned isa_width(Isa isa) { return table(isa).width; }

void train_lanes(Isa isa, const LaneBlock& x, const LaneVector& t, LaneNetwork& net,
                 const std::vector<std::uint32_t>& order, double learning_rate) {
  const auto& k = checked(isa, x.lanes);
  if (net.lanes != x.lanes || net.inputs != x.inputs || t.size() != x.samples * x.lanes ||
      net.w.size() != x.lanes * x.inputs || net.b.size() != x.lanes) {
    throw std::invalid_argument("train_lanes: block, targets and network sizes disagree");
  }
  for (auto s : order) {
    if (s >= x.samples) throw std::invalid_argument("train_lanes: order names a sample the block lacks");
  }
  const Visit visit = visit_of(x, true);
  k.train(x.x.data(), t.data(), net.w.data(), net.b.data(), x.lanes, x.inputs, x.samples, order.data(), order.size(),
          learning_rate, visit.quarters());
  for (double& w : net.w) w = w == 0.0 ? 0.0 : w;  // a zero weight as +0, whatever path made it
}

void evaluate_lanes(Isa isa, const LaneBlock& x, const LaneNetwork& net, LaneVector& y) {
  const auto& k = checked(isa, x.lanes);
  if (net.lanes != x.lanes || net.inputs != x.inputs) throw std::invalid_argument("evaluate_lanes: sizes disagree");
  y.assign(x.samples * x.lanes, 0.0);
  const Visit visit = visit_of(x, false);
  k.evaluate(x.x.data(), net.w.data(), net.b.data(), x.lanes, x.inputs, x.samples, y.data(), visit.quarters());
}

double tanh_fixed(double a) { return kernel::kPortable.tanh(a); }

double neuron_output(const double* w, double b, const double* x, std::size_t inputs) {
  LaneBlock one;
  one.lanes = 1;
  one.inputs = inputs;
  one.samples = 1;
  const Visit visit = visit_of(one, false);
  double y = 0.0;
  kernel::kPortable.evaluate(x, w, &b, 1, inputs, 1, &y, visit.quarters());
  return y;
}

std::vector<std::uint32_t> epoch_order(std::uint64_t seed, unsigned epochs, std::size_t samples, bool shuffled) {
  Rng rng(seed);
  std::vector<std::uint32_t> out;
  out.reserve(static_cast<std::size_t>(epochs) * samples);
  std::vector<std::uint32_t> order(samples);
  for (unsigned e = 0; e < epochs; ++e) {
    std::iota(order.begin(), order.end(), 0U);
    if (!shuffled) {
      out.insert(out.end(), order.begin(), order.end());
      continue;
    }
    // Fisher-Yates with our own draws, so the order is the same on every platform.
    for (std::size_t i = samples; i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
    out.insert(out.end(), order.begin(), order.end());
  }
  return out;
}

}  // namespace updraft::learning
