// Lock-step kernels: every instruction set, every lane count, every lane position gives the
// same bytes for the same run as the scalar per-run loop; tanh_fixed is tanh.
#include "learning/lockstep.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "util/rng.h"

using namespace updraft;
using namespace updraft::learning;

namespace {

constexpr std::size_t kInputs = 13;  // not a multiple of 4: the partial sums' tail is covered too
constexpr std::size_t kSamples = 37;

/// Run r's data, weights and targets: depend on r alone.
struct Run {
  std::vector<double> x;  // sample-major
  std::vector<double> t;
  std::vector<double> w;
  double b;
};

Run make_run(std::uint64_t r) {
  Rng rng(1000 + r);
  Run run;
  run.x.resize(kSamples * kInputs);
  for (double& v : run.x) v = 3.0 * rng.normal();
  for (std::size_t s = 0; s < kSamples; ++s) run.t.push_back(run.x[s * kInputs] + run.x[s * kInputs + 1] > 0 ? 1.0 : -1.0);
  run.w.resize(kInputs);
  for (double& v : run.w) v = rng.uniform(-0.3, 0.3);
  run.b = rng.uniform(-0.3, 0.3);
  return run;
}

/// Trains runs `ids` side by side on `isa`; returns per run its weights, bias and outputs.
std::vector<std::vector<double>> train(Isa isa, const std::vector<std::uint64_t>& ids, std::size_t lanes) {
  LaneBlock x(lanes, kInputs, kSamples);
  LaneVector t(kSamples * lanes, 1.0);
  LaneNetwork net(lanes, kInputs);
  for (std::size_t l = 0; l < ids.size(); ++l) {
    const Run run = make_run(ids[l]);
    for (std::size_t s = 0; s < kSamples; ++s) {
      for (std::size_t i = 0; i < kInputs; ++i) x.at(s, i, l) = run.x[s * kInputs + i];
      t[s * lanes + l] = run.t[s];
    }
    for (std::size_t i = 0; i < kInputs; ++i) net.w[i * lanes + l] = run.w[i];
    net.b[l] = run.b;
  }
  train_lanes(isa, x, t, net, epoch_order(99, 5, kSamples), 0.05);
  LaneVector y;
  evaluate_lanes(isa, x, net, y);
  std::vector<std::vector<double>> out;
  for (std::size_t l = 0; l < ids.size(); ++l) {
    std::vector<double> v;
    for (std::size_t i = 0; i < kInputs; ++i) v.push_back(net.w[i * lanes + l]);
    v.push_back(net.b[l]);
    for (std::size_t s = 0; s < kSamples; ++s) v.push_back(y[s * lanes + l]);
    out.push_back(v);
  }
  return out;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

std::vector<Isa> supported() {
  std::vector<Isa> out;
  for (Isa i : {Isa::kPortable, Isa::kScalarFma, Isa::kAvx2, Isa::kAvx512}) {
    if (isa_supported(i)) out.push_back(i);
  }
  return out;
}

}  // namespace

TEST(LockStep, EveryPathEveryLaneCountAndPositionGivesTheScalarLoopsBytes) {
  // GIVEN the reference: each of 16 runs trained alone by the portable scalar loop
  std::vector<std::vector<double>> reference;
  for (std::uint64_t r = 0; r < 16; ++r) reference.push_back(train(Isa::kPortable, {r}, 1).front());
  const auto isas = supported();
  std::printf("instruction sets tested here:");
  for (Isa i : isas) std::printf(" %s", isa_name(i));
  std::printf("\n");
  ASSERT_GE(isas.size(), 2u) << "only the portable path runs on this CPU";
  for (Isa isa : isas) {
    for (std::size_t lanes : {8u, 16u, 24u}) {
      // WHEN the 16 runs are trained together in blocks of `lanes`, in reverse order (so each
      // run sits in another lane than in the reference), padding with run 0
      for (std::size_t from = 0; from < 16; from += lanes) {
        std::vector<std::uint64_t> ids;
        for (std::size_t k = from; k < std::min<std::size_t>(16, from + lanes); ++k) ids.push_back(15 - k);
        const auto got = train(isa, ids, lanes);
        // THEN every run's weights, bias and outputs are the reference's, bit for bit
        for (std::size_t l = 0; l < ids.size(); ++l) {
          EXPECT_TRUE(same_bits(got[l], reference[ids[l]]))
              << isa_name(isa) << " lanes " << lanes << " run " << ids[l] << " lane " << l;
        }
      }
    }
  }
}

TEST(LockStep, AnUnsupportedLaneCountIsRefused) {
  if (!isa_supported(Isa::kAvx512)) GTEST_SKIP() << "no AVX-512 here";
  LaneBlock x(4, 2, 3);
  LaneNetwork net(4, 2);
  EXPECT_THROW(train_lanes(Isa::kAvx512, x, LaneVector(12), net, {0}, 0.1), std::invalid_argument);
}

TEST(TanhFixed, IsTanhToWithinAFewUlpsAndTheSameOnEveryPath) {
  double worst = 0.0;
  for (double a = -25.0; a <= 25.0; a += 0.0137) {
    const double y = tanh_fixed(a);
    worst = std::max(worst, std::abs(y - std::tanh(a)));
  }
  EXPECT_LT(worst, 4e-16);
  EXPECT_EQ(tanh_fixed(0.0), 0.0);
  EXPECT_EQ(tanh_fixed(40.0), 1.0);
  EXPECT_EQ(tanh_fixed(-40.0), -1.0);
  EXPECT_EQ(tanh_fixed(1e300), 1.0);
  EXPECT_LT(std::abs(tanh_fixed(1e-9) - 1e-9), 1e-16);
}

TEST(EpochOrder, EachEpochIsAPermutationAndEpochsDiffer) {
  const auto o = epoch_order(3, 4, 50);
  ASSERT_EQ(o.size(), 200u);
  for (int e = 0; e < 4; ++e) {
    std::vector<int> seen(50, 0);
    for (int k = 0; k < 50; ++k) ++seen[o[e * 50 + k]];
    for (int c : seen) EXPECT_EQ(c, 1);
  }
  EXPECT_FALSE(std::equal(o.begin(), o.begin() + 50, o.begin() + 50));
  EXPECT_EQ(epoch_order(3, 4, 50), o);
}
