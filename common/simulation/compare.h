#pragma once
/// Every detector on the same simulated flights: the experiment's thermal field (its live
/// block), its sensor noise, Dryden gusts, and, in closed loop, gliders that circle when
/// their detector says so (as ArduSoar does) and leave when the lift fades. The same
/// seeds for every method; scored against the air's truth. Pure: no DDS, no clock.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "detection/detectors.h"
#include "simulation/bootstrap.h"
#include "experiment/config.h"
#include "simulation/scoring.h"

namespace updraft::simulation {

/// One glider's scores with one method.
struct GliderScore {
  double hours = 0.0;
  std::size_t encounters = 0, missed = 0, detected = 0, false_alarms = 0;
  double delay_sum_s = 0.0, max_delay_s = 0.0;
  double gain_m = 0.0;                  ///< closed loop: end - start altitude
  double circling_s = 0.0;
  /// Closed loop, while circling within two radii of a thermal: the height gained, and what
  /// a circle of the same bank centred on that thermal would have gained at the aircraft's
  /// circling sink (the ideal climb).
  double climb_in_thermal_m = 0.0, ideal_climb_m = 0.0, circling_in_thermal_s = 0.0;
  double sink_s = 0.0, rising_in_sink_s = 0.0;  ///< time where the true w <= 0, and of it "rising"
  std::size_t estimates = 0, estimates_near = 0;
  std::vector<double> centre_errors_m, nees;
};

struct MethodComparison {
  std::string method;
  std::string id;
  std::size_t flights = 0;
  double hours = 0.0;
  std::size_t encounters = 0;
  std::size_t missed = 0;
  double mean_delay_s = 0.0;  ///< over detected encounters, all flights
  double max_delay_s = 0.0;
  double false_alarms_per_hour = 0.0;
  std::size_t estimates = 0;             ///< thermal estimates made (ekf, locator)
  std::size_t estimates_near = 0;        ///< of them, made within two radii of a thermal
  double median_centre_error_m = NAN;    ///< of those, estimate to that thermal's centre
  double mean_nees = NAN;                ///< position NEES (2 dof: 2 when consistent), ekf
  double altitude_gain_m_per_h = NAN;    ///< closed loop: (end - start) altitude per flight hour
  double circling_fraction = NAN;        ///< closed loop: share of the time spent circling
  /// 95 % intervals, bootstrap over the gliders.
  Interval false_alarms_per_hour_i, mean_delay_i, missed_fraction_i, rising_in_sink_i;
  Interval altitude_gain_i;    ///< closed loop, m per hour
  Interval climb_fraction_i;   ///< closed loop: climb in thermals over the ideal climb
  Interval nees_i;             ///< ekf
  std::vector<GliderScore> gliders;
};

/// One glider's flight for plots: per step.
struct FlightTrace {
  std::vector<double> t_s, x_m, y_m, z_m, true_w_m_s, gust_m_s;
  std::vector<int> verdict;  ///< -1 before the first call
  std::vector<bool> circling;
};

struct Comparison {
  std::vector<MethodComparison> methods;
  /// The first glider's flight per method (closed loop: each its own; open loop: all the
  /// same path, so the traces differ only in the verdicts).
  std::vector<FlightTrace> first_flight;
  double straight_glide_gain_m_per_h = 0.0;  ///< what gliding straight on loses
  bool closed_loop = false;
};

/// Closed loop: each method's own rule for when to circle and where (the EKF's thermalling
/// advice and centre, the learned detector's centring, ...), or one rule for all: circle on
/// "rising", leave after the live block's exit_after_s without it (once min_circling_s has
/// passed), steer the circle onto a locator's estimate (experiment/compare.cpp), so that the
/// methods differ only in their calls.
enum class ClosedLoopPolicy { kOwn, kCommon };

struct CompareOptions {
  unsigned gliders = 64;
  unsigned threads = 0;    ///< 0: as many as the machine has cores (the scores do not depend on it)
  double alpha_rad = 0.0;  ///< angle of attack flown (the neuron's, usually)
  detection::DetectorOptions detector;  ///< base parameters (the neuron's model)
  std::optional<learning::Model> learned_model;  ///< the learned method's model
  std::vector<detection::Method> methods;
  /// A method's own options where given (its tuned settings), else `detector`'s.
  std::map<detection::Method, detection::DetectorOptions> per_method;
  bool closed_loop = false;  ///< the pilot follows each method's advice (else all fly the route)
  ClosedLoopPolicy policy = ClosedLoopPolicy::kOwn;
};

Comparison compare_detectors(const experiment::ExperimentSpec& spec, const detection::SinkPolar& polar, const CompareOptions& options);

/// The noises the thermal EKF assumes (EkfOptions): process noise per second, measurement
/// noise, and the variance of its first guess of the centre.
struct EkfNoise {
  double q_strength_sd = 0.001, q_other_sd = 0.03, r_m_s = 0.45, initial_position_var_m2 = 400.0;
};
/// The thermal EKF with one setting of its noises, on the same flights as compare_detectors:
/// how consistent it is (its NEES against the 2 of a consistent position estimate) and what
/// it climbs.
struct EkfTuning {
  EkfNoise noise;
  MethodComparison open_loop;
  std::optional<MethodComparison> closed_loop;  ///< where the scenario flies closed loop
};
/// Every setting of `grid`, in order; the other EKF settings are options'.
std::vector<EkfTuning> tune_ekf(const experiment::ExperimentSpec& spec, const detection::SinkPolar& polar, const CompareOptions& options,
                                const std::vector<EkfNoise>& grid);
/// The index of the most consistent setting: its open-loop mean NEES nearest 2 (in ratio,
/// |log(NEES / 2)|); none for an empty list or where no setting made an estimate.
std::optional<std::size_t> most_consistent(const std::vector<EkfTuning>& tunings);

}  // namespace updraft::simulation
