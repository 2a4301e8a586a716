#pragma once
/// Thermal detectors: each watches one aircraft's observations and calls the air rising,
/// sinking or uncertain, some with an estimate of the thermal (centre, strength, radius).
///  - neuron:  the paper's network (a checkpoint from a sweep) on a window of samples;
///  - netto:   a total-energy-compensated netto variometer, low-passed, with a threshold;
///  - ekf:     ArduSoar (Tabor et al. 2018, ArduPilot AP_Soaring): a low-passed netto
///             trigger, then a 4-state EKF of a Gaussian thermal [W, R, x, y] fed netto;
///  - locator: XCSoar's thermal locator: the lift- and recency-weighted centroid of the
///             positions where the aircraft climbed while circling.
/// Pure: no clock, no I/O; one instance per aircraft, observations in time order.

#include <Eigen/Core>
#include <algorithm>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "detection/kinematics.h"
#include "learning/classifier.h"
#include "learning/metrics.h"

namespace updraft::detection {

/// A thermal as a detector estimates it, in the observations' frame.
struct ThermalEstimate {
  double x_m = 0.0;
  double y_m = 0.0;
  double strength_m_s = 0.0;  ///< vertical air speed at the centre
  double radius_m = 0.0;      ///< Gaussian radius: w = W exp(-(r/R)^2)
  /// Of [W, R, x, y]; absent where the method does not give one (locator).
  std::optional<Eigen::Matrix4d> covariance;
};

struct Call {
  learning::Verdict verdict = learning::Verdict::kUncertain;
  /// In (-1, 1): the network output, or tanh(netto / 1 m/s) for the netto-based methods,
  /// so that every method fills ThermalDetection.output the same way.
  double output = 0.0;
  double netto_m_s = kNotMeasured;  ///< the netto the call was made on, where used
  std::optional<ThermalEstimate> thermal;
  /// The method's own advice to circle here (ekf only); others leave it to the pilot.
  std::optional<bool> thermalling;
};

class Detector {
 public:
  virtual ~Detector() = default;
  /// nullopt while the method has too little history to call.
  virtual std::optional<Call> observe(const Observation& o) = 0;
  /// Method and parameters, e.g. "netto(threshold 0.5 m/s, tau 3 s)"; goes into
  /// ThermalDetection.model_id.
  virtual std::string id() const = 0;
  /// Inputs the method would use that the observations lack (reported once, see
  /// missing_inputs_seen): it runs on what there is.
  virtual std::vector<std::string> missing_inputs() const { return {}; }
  /// How many there are (cheap, for a check on every observation).
  virtual std::size_t missing_count() const { return 0; }
};

enum class Method { kNeuron, kNetto, kEkf, kLocator, kMlp, kLearned };
/// "neuron", "netto", "ekf", "locator", "mlp", "learned"; throws InputError naming the allowed
/// ones. "neuron" runs whatever network its checkpoint holds; "mlp" insists on a hidden
/// layer; "learned" on a learned detector's checkpoint (format version 3).
Method method_from_name(const std::string& name);
std::string method_name(Method m);
/// The four that need no special checkpoint: neuron, netto, ekf, locator.
std::vector<Method> all_methods();
/// Whether the method runs a checkpoint (--model): neuron, mlp, learned.
bool method_needs_model(Method m);

struct DetectorOptions;
/// The one table of the methods: a new detector is its class and one row here (and its
/// enumerator). The CLI's method lists, their help and make_detector read it.
struct MethodEntry {
  Method method;
  const char* name;
  const char* summary;  ///< for help texts
  bool needs_model;     ///< runs a checkpoint (--model)
  bool needs_polar;     ///< the aircraft's sink polar
  std::unique_ptr<Detector> (*make)(const DetectorOptions&, const SinkPolar* polar_or_null);
};
const std::vector<MethodEntry>& method_table();
/// Every method's name, in the table's order ("neuron", "netto", ...), and as one
/// comma-separated line.
std::vector<std::string> method_names();
std::string method_list();
/// What updraft-detector and updraft live run unless told otherwise: the method that did best
/// in `updraft compare` and on simulated and real logs (README, "Which detector, and why").
inline constexpr const char* kDefaultMethodName = "learned";

struct NettoOptions {
  double threshold_m_s = 0.5;  ///< rising above +threshold, sinking below -threshold
  double off_m_s = kNotMeasured;  ///< once rising, until below this (hysteresis); NaN: the threshold
  double tau_s = 3.0;          ///< first-order low pass on netto
};

struct EkfOptions {
  // ArduPilot AP_Soaring defaults (SOAR_Q1, SOAR_Q2, SOAR_R, SOAR_VSPEED and the
  // controller's initial state and covariance). Q1 and Q2 are standard deviations that
  // AP_Soaring squares and adds once per filter update; here they are squared and added
  // per second of flight, so that logs with fixes seconds apart get the same noise rate.
  double q_strength_sd = 0.001;
  double q_other_sd = 0.03;
  double r_m_s = 0.45;                 ///< netto measurement noise (standard deviation)
  double trigger_m_s = 0.7;            ///< low-passed netto above which thermalling starts
  // After min_thermalling_s, thermalling ends (as AP_Soaring's LoiterStatus does) when the
  // climb expected on the circle falls below the McCready setting (THERMAL_WEAK), or the
  // aircraft's low-passed climb is negative or it is below where it started (ALT_LOST).
  double mccready_m_s = 0.0;           ///< AP_Soaring: a polynomial in altitude; here a constant
  double climb_tau_s = 10.0;           ///< low pass on the aircraft's total-energy climb
  double min_radius_m = 40.0;          ///< the radius estimate is kept at least this (AP_Soaring)
  double initial_strength_m_s = 2.0;
  double initial_radius_m = 80.0;
  double initial_strength_var = 0.0049;
  double initial_radius_var = 400.0;
  double initial_position_var = 400.0;
  double distance_ahead_m = 50.0;      ///< the centre is first assumed this far ahead
  /// The circle the climb is estimated on (ArduPilot: its loiter radius): 40 deg of bank,
  /// radius V^2 / (g tan 40 deg), 49 m at 20 m/s.
  double circling_bank_rad = 0.6981;
  double min_thermalling_s = 20.0;     ///< before an exit is allowed
  double tau_s = 3.0;                  ///< the trigger's low pass
};

struct LocatorOptions {
  NettoOptions netto;
  double window_s = 60.0;   ///< positions older than this are forgotten
  double recency_s = 20.0;  ///< weight decays as exp(-age / recency)
  std::size_t min_points = 5;
};

/// Where the learned detector says the thermal is (it learns whether; this says where).
enum class Centring { kLocator, kEkf };

/// A "rising" call held back until the method has made it for `confirm_s` without a break
/// (a call that is not "rising", or a gap in its calls, starts the wait again): episodes
/// shorter than that are never called, longer ones are called `confirm_s` late, and end when
/// the method's do. Meanwhile the call is "uncertain" and the method's advice to circle (the
/// EKF's) is held back with it; its estimate of the thermal is passed on as it is. Pure:
/// times from the observations.
class Confirmation {
 public:
  explicit Confirmation(double confirm_s) : confirm_s_(confirm_s) {}
  /// Whether a "rising" from the method at `t_s` (`rising`) is called.
  bool confirmed(double t_s, bool rising) {
    if (!rising) {
      holding_ = false;
      return false;
    }
    if (!holding_) holding_ = true, since_s_ = t_s;
    return t_s - since_s_ >= confirm_s_ - 1e-9;  // times summed step by step (t += dt) fall short by an ulp
  }
  void restart() { holding_ = false; }  ///< a gap: the method starts again
 private:
  double confirm_s_;
  bool holding_ = false;  ///< "rising" since since_s_
  double since_s_ = 0.0;
};

struct DetectorOptions {
  Method method = Method::kNetto;
  /// "rising" called once the method has said it this long (Confirmation); 0: at once.
  double confirm_s = 0.0;
  Centring learned_centring = Centring::kLocator;  ///< learned: the locator's estimate, or the EKF's
  std::optional<learning::Model> model;  ///< neuron, mlp, learned: required
  double certainty_tolerance = 0.1;      ///< neuron: certain within this of +-1
  NettoOptions netto;
  EkfOptions ekf;
  LocatorOptions locator;
};

/// One detector for one aircraft. Throws InputError when the method lacks what it needs
/// (the neuron without a model, the others without a polar; the neuron needs none).
std::unique_ptr<Detector> make_detector(const DetectorOptions& options, const SinkPolar* polar);
inline std::unique_ptr<Detector> make_detector(const DetectorOptions& options, const SinkPolar& polar) {
  return make_detector(options, &polar);
}

/// ArduSoar's thermal filter alone: state [W, R, x, y], measurement netto at the aircraft
/// h = W exp(-((x_a - x)^2 + (y_a - y)^2) / R^2).
class ThermalEkf {
 public:
  using Vector = Eigen::Vector4d;
  using Matrix = Eigen::Matrix4d;
  ThermalEkf(Vector x0, Matrix p0, Matrix q_per_s, double r_var) : x_(x0), p_(p0), q_(q_per_s), r_(r_var) {}

  /// Random-walk prediction over dt_s (the centre moved by the drift, metres east and
  /// north), then the update with netto `z_m_s` measured at (x_m, y_m). Returns the
  /// innovation.
  double step(double dt_s, double x_m, double y_m, double z_m_s, double drift_east_m = 0.0, double drift_north_m = 0.0);
  /// Keeps the radius estimate at least `r_m`.
  void clamp_radius(double r_m) { x_(1) = std::max(x_(1), r_m); }
  /// The measurement model and its Jacobian at the current state.
  double expected(double x_m, double y_m) const;
  Eigen::RowVector4d jacobian(double x_m, double y_m) const;

  const Vector& state() const { return x_; }
  const Matrix& covariance() const { return p_; }

 private:
  Vector x_;
  Matrix p_;
  Matrix q_;
  double r_;
};

}  // namespace updraft::detection
