#pragma once
/// The model code of the sweep's stages for one work order, as pure functions: the
/// atmosphere's air truth and the glider's flight through it, laid out the way the wire and
/// the kernel hold them. An order's data sets come one after another: each run's training
/// set, then each control alpha's control set. The DDS layer only packs these arrays into
/// samples and checks what arrives (dds/wire.h).

#include <cstdint>
#include <vector>

#include "experiment/flight_columns.h"
#include "experiment/plan.h"
#include "experiment/run.h"

namespace updraft::experiment {

/// Sizes of an order's data sets (all runs and control sets of one order are of one variant).
struct OrderLayout {
  std::size_t runs = 0;
  std::size_t controls = 0;
  std::size_t training_samples = 0;  ///< per run
  std::size_t control_samples = 0;   ///< per control set
  std::size_t per_sample = 1;        ///< flight states per air sample (states_per_sample)

  std::size_t air_samples() const { return runs * training_samples + controls * control_samples; }
  std::size_t states() const { return air_samples() * per_sample; }
  /// Where run i's training set, or control set j's, starts (in air samples).
  std::size_t run_from(std::size_t i) const { return i * training_samples; }
  std::size_t control_from(std::size_t j) const { return runs * training_samples + j * control_samples; }
};

/// The layout of an order of `runs` (plan-wide keys, one variant) with these control alphas.
/// Throws std::invalid_argument for no runs or runs of several variants.
OrderLayout order_layout(const SweepPlan& plan, const std::vector<RunKey>& runs,
                         const std::vector<std::uint32_t>& control_alphas);

/// The atmosphere's stage: the air's truth of every data set of the order, into w_m_s and
/// h_m_s (layout.air_samples() values each).
void order_air(const SweepPlan& plan, const std::vector<RunKey>& runs, const std::vector<std::uint32_t>& control_alphas,
               double* w_m_s, double* h_m_s);

/// The glider's stage: flies the order's air (as order_air lays it out) into `out`, which has
/// layout.states() rows. The bits are those of fly() on each data set alone.
void order_flight(const SweepPlan& plan, const std::vector<RunKey>& runs, const std::vector<std::uint32_t>& control_alphas,
                  const double* w_m_s, const double* h_m_s, const FlightColumnsOut& out);

}  // namespace updraft::experiment
