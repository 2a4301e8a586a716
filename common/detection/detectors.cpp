#include "detection/detectors.h"

#include <Eigen/Dense>
#include <cmath>
#include <fmt/format.h>
#include <set>

#include "detection/learned_inputs.h"
#include "util/error.h"
#include "util/units.h"
#include "physics/turn.h"

namespace updraft::detection {

namespace {

/// First-order low pass on an irregularly sampled signal; starts at its first input.
class LowPass {
 public:
  explicit LowPass(double tau_s) : tau_s_(tau_s) {}
  double update(double x, double dt_s) {
    if (!started_) {
      y_ = x;
      started_ = true;
    } else {
      y_ += dt_s / (tau_s_ + dt_s) * (x - y_);
    }
    return y_;
  }
  void reset() { started_ = false; }

 private:
  double tau_s_;
  double y_ = 0.0;
  bool started_ = false;
};

/// Netto's verdict with hysteresis: "rising" once above the threshold, until at or below
/// off_m_s (the threshold itself where NaN: "rising" exactly while above it); "sinking" below
/// -threshold.
class NettoVerdict {
 public:
  explicit NettoVerdict(const NettoOptions& o)
      : on_(o.threshold_m_s), off_(std::isfinite(o.off_m_s) ? o.off_m_s : o.threshold_m_s) {}
  learning::Verdict operator()(double netto_m_s) {
    rising_ = rising_ ? netto_m_s > off_ : netto_m_s > on_;
    if (rising_) return learning::Verdict::kRising;
    return netto_m_s < -on_ ? learning::Verdict::kSinking : learning::Verdict::kUncertain;
  }
  void reset() { rising_ = false; }

 private:
  double on_, off_;
  bool rising_ = false;
};

std::string netto_text(const NettoOptions& o) {
  return std::isfinite(o.off_m_s) && o.off_m_s != o.threshold_m_s
             ? fmt::format("threshold {} m/s until below {} m/s", o.threshold_m_s, o.off_m_s)
             : fmt::format("threshold {} m/s", o.threshold_m_s);
}

/// Netto scores into (-1, 1) like a network output: tanh(netto / 1 m/s).
double netto_output(double netto_m_s) { return std::tanh(netto_m_s); }

class NeuronDetector final : public Detector {
 public:
  NeuronDetector(std::shared_ptr<const learning::Model> model, double tolerance)
      : model_ptr_(std::move(model)), model_(*model_ptr_), tolerance_(tolerance) {}

  std::optional<Call> observe(const Observation& o) override {
    const auto& spec = model_.classifier.spec;
    if (!window_.empty() && o.t_s <= last_t_s_) window_.clear();  // a new flight, or out of order
    last_t_s_ = o.t_s;
    window_.push_back(o.m);
    if (window_.size() > spec.window) window_.pop_front();
    if (window_.size() < spec.window) return std::nullopt;
    std::vector<physics::FlightMeasurement> samples(window_.begin(), window_.end());
    Eigen::VectorXd x(static_cast<Eigen::Index>(spec.input_count()));
    learning::fill_inputs(spec, samples.data(), x);
    // What was not measured is set to its training mean: it scales to 0 and adds nothing.
    const auto f_count = static_cast<Eigen::Index>(spec.features.size());
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      if (std::isfinite(x(i))) continue;
      x(i) = model_.classifier.scaling.mean(i);
      missing_.insert(learning::feature_name(spec.features[static_cast<std::size_t>(i % f_count)]));
    }
    Call c;
    c.output = model_.classifier.output(x);
    c.verdict = learning::classify(c.output, tolerance_);
    return c;
  }

  std::string id() const override { return model_.model_id; }
  std::vector<std::string> missing_inputs() const override { return {missing_.begin(), missing_.end()}; }
  std::size_t missing_count() const override { return missing_.size(); }

 private:
  std::shared_ptr<const learning::Model> model_ptr_;
  const learning::Model& model_;
  double tolerance_;
  std::deque<physics::FlightMeasurement> window_;
  double last_t_s_ = 0.0;
  std::set<std::string> missing_;
};

class NettoDetector final : public Detector {
 public:
  NettoDetector(const SinkPolar& polar, NettoOptions options)
      : kinematics_(polar), options_(options), filter_(options.tau_s), verdict_(options) {}

  std::optional<Call> observe(const Observation& o) override {
    const auto m = kinematics_.update(o);
    if (!m) {
      filter_.reset();
      verdict_.reset();
      return std::nullopt;
    }
    Call c;
    c.netto_m_s = filter_.update(m->netto_m_s, m->dt_s);
    c.verdict = verdict_(c.netto_m_s);
    c.output = netto_output(c.netto_m_s);
    return c;
  }

  std::string id() const override { return fmt::format("netto({}, tau {} s)", netto_text(options_), options_.tau_s); }

 private:
  Kinematics kinematics_;
  NettoOptions options_;
  LowPass filter_;
  NettoVerdict verdict_;
};

class EkfDetector final : public Detector {
 public:
  EkfDetector(const SinkPolar& polar, EkfOptions options)
      : kinematics_(polar), options_(options), trigger_(options.tau_s), speed_(options.tau_s), climb_(options.climb_tau_s) {}

  std::optional<Call> observe(const Observation& o) override {
    const auto m = kinematics_.update(o);
    if (!m) {
      trigger_.reset();
      speed_.reset();
      climb_.reset();
      filter_.reset();
      return std::nullopt;
    }
    Call c;
    c.netto_m_s = trigger_.update(m->netto_m_s, m->dt_s);
    c.output = netto_output(c.netto_m_s);
    airspeed_m_s_ = speed_.update(o.m.airspeed_m_s, m->dt_s);
    const double climb_m_s = climb_.update(m->te_climb_m_s, m->dt_s);
    density_ratio_ = m->density_ratio;
    if (filter_) {
      const bool wind = measured(o.wind_east_m_s) && measured(o.wind_north_m_s);
      filter_->step(m->dt_s, o.x_m, o.y_m, m->netto_m_s, wind ? o.wind_east_m_s * m->dt_s : 0.0,
                    wind ? o.wind_north_m_s * m->dt_s : 0.0);
      filter_->clamp_radius(options_.min_radius_m);
      thermalling_s_ += m->dt_s;
      const bool weak = expected_climb_m_s() < options_.mccready_m_s;
      const bool lost = climb_m_s < 0.0 || o.z_m < start_z_m_;
      if (!healthy() || (thermalling_s_ >= options_.min_thermalling_s && (weak || lost))) {
        filter_.reset();
        armed_ = false;  // re-armed when the low-passed netto falls below the trigger
      }
    } else if (armed_ && c.netto_m_s > options_.trigger_m_s) {
      start(o, m->track_rad);
    }
    if (c.netto_m_s < options_.trigger_m_s) armed_ = true;
    if (filter_) {
      const auto& x = filter_->state();
      c.verdict = learning::Verdict::kRising;
      c.thermal = ThermalEstimate{x(2), x(3), x(0), x(1), filter_->covariance()};
    } else {
      c.verdict = c.netto_m_s < -options_.trigger_m_s ? learning::Verdict::kSinking : learning::Verdict::kUncertain;
    }
    c.thermalling = filter_.has_value();
    return c;
  }

  std::string id() const override {
    return fmt::format("ekf(trigger {} m/s, McCready {} m/s, q {} {}, r {} m/s)", options_.trigger_m_s,
                       options_.mccready_m_s, options_.q_strength_sd, options_.q_other_sd, options_.r_m_s);
  }

 private:
  void start(const Observation& o, double track_rad) {
    ThermalEkf::Vector x0(options_.initial_strength_m_s, options_.initial_radius_m,
                          o.x_m + options_.distance_ahead_m * std::sin(track_rad),
                          o.y_m + options_.distance_ahead_m * std::cos(track_rad));
    const ThermalEkf::Matrix p0 =
        Eigen::Vector4d(options_.initial_strength_var, options_.initial_radius_var, options_.initial_position_var,
                        options_.initial_position_var)
            .asDiagonal();
    const double q1 = options_.q_strength_sd * options_.q_strength_sd, q2 = options_.q_other_sd * options_.q_other_sd;
    const ThermalEkf::Matrix q = Eigen::Vector4d(q1, q2, q2, q2).asDiagonal();
    filter_.emplace(x0, p0, q, options_.r_m_s * options_.r_m_s);
    thermalling_s_ = 0.0;
    start_z_m_ = o.z_m;
  }

  /// What circling at the controller's bank would climb in the estimated thermal: its
  /// lift on a circle of that bank's radius around the centre, less the circling sink, at
  /// the low-passed airspeed (a noisy airspeed would make the sink jump).
  double expected_climb_m_s() const {
    const auto& x = filter_->state();
    const double v = airspeed_m_s_;
    const double radius_m = physics::turn_radius_m(v, options_.circling_bank_rad);
    const double lift = x(0) * std::exp(-(radius_m * radius_m) / (x(1) * x(1)));
    return lift - kinematics_.polar().sink_m_s(v, options_.circling_bank_rad, density_ratio_);
  }

  bool healthy() const {
    const auto& x = filter_->state();
    return x.allFinite() && filter_->covariance().allFinite() && x(1) > 1.0;
  }

  Kinematics kinematics_;
  EkfOptions options_;
  LowPass trigger_;
  LowPass speed_;
  LowPass climb_;
  double airspeed_m_s_ = 0.0;
  double density_ratio_ = 1.0;
  double start_z_m_ = 0.0;
  std::optional<ThermalEkf> filter_;
  double thermalling_s_ = 0.0;
  bool armed_ = true;
};

class LocatorDetector final : public Detector {
 public:
  LocatorDetector(const SinkPolar& polar, LocatorOptions options)
      : kinematics_(polar), options_(options), filter_(options.netto.tau_s), verdict_(options.netto) {}

  std::optional<Call> observe(const Observation& o) override {
    const auto m = kinematics_.update(o);
    if (!m) {
      filter_.reset();
      verdict_.reset();
      points_.clear();
      return std::nullopt;
    }
    Call c;
    c.netto_m_s = filter_.update(m->netto_m_s, m->dt_s);
    c.verdict = verdict_(c.netto_m_s);
    c.output = netto_output(c.netto_m_s);
    while (!points_.empty() && o.t_s - points_.front().t_s > options_.window_s) points_.pop_front();
    if (measured(o.wind_east_m_s) && measured(o.wind_north_m_s)) {
      for (auto& p : points_) {  // where the air each climbed in has drifted to by now
        p.x_m += o.wind_east_m_s * m->dt_s;
        p.y_m += o.wind_north_m_s * m->dt_s;
      }
    }
    if (!m->circling) return c;
    points_.push_back({o.t_s, o.x_m, o.y_m, m->netto_m_s});
    double sw = 0.0, sx = 0.0, sy = 0.0, sl = 0.0;
    std::size_t lifting = 0;
    for (const auto& p : points_) {
      if (p.netto_m_s <= 0.0) continue;
      const double w = p.netto_m_s * std::exp(-(o.t_s - p.t_s) / options_.recency_s);
      sw += w;
      sx += w * p.x_m;
      sy += w * p.y_m;
      sl += w * p.netto_m_s;
      ++lifting;
    }
    if (lifting < options_.min_points || !(sw > 0.0)) return c;
    ThermalEstimate e;
    e.x_m = sx / sw;
    e.y_m = sy / sw;
    e.strength_m_s = sl / sw;
    double sd2 = 0.0;
    for (const auto& p : points_) {
      if (p.netto_m_s <= 0.0) continue;
      const double w = p.netto_m_s * std::exp(-(o.t_s - p.t_s) / options_.recency_s);
      sd2 += w * ((p.x_m - e.x_m) * (p.x_m - e.x_m) + (p.y_m - e.y_m) * (p.y_m - e.y_m));
    }
    e.radius_m = std::sqrt(sd2 / sw);  // the spread of the lift it flew through, not a fit
    c.thermal = e;
    return c;
  }

  std::string id() const override {
    return fmt::format("locator({}, window {} s, recency {} s)", netto_text(options_.netto), options_.window_s,
                       options_.recency_s);
  }

 private:
  struct Point {
    double t_s, x_m, y_m, netto_m_s;
  };
  Kinematics kinematics_;
  LocatorOptions options_;
  LowPass filter_;
  NettoVerdict verdict_;
  std::deque<Point> points_;
};

/// A detector learned from simulated flights with truth (experiment/learned.h): its model
/// on the recent past (detection/learned_inputs.h) calls the air, with hysteresis; while the
/// aircraft circles, the locator's centroid says where the thermal is (the learned model
/// says whether, the locator where).
class LearnedDetector final : public Detector {
 public:
  LearnedDetector(std::shared_ptr<const learning::Model> model, const SinkPolar& polar, LocatorOptions locator,
                  EkfOptions ekf, Centring centring)
      : model_ptr_(std::move(model)),
        model_(*model_ptr_->detector),
        kinematics_(polar),
        locator_(polar, locator),
        ekf_(polar, ekf),
        ekf_min_radius_m_(ekf.min_radius_m),
        centring_(centring),
        summary_(static_cast<Eigen::Index>(kSummaryInputs)),
        series_(static_cast<Eigen::Index>(kSeriesChannels * model_.series_length())) {
    if (model_.summary_inputs() != kSummaryInputs)
      throw InputError(fmt::format("learned model {}: {} summary inputs, this build computes {}", model_ptr_->model_id,
                                   model_.summary_inputs(), kSummaryInputs));
    if (model_.series_span_s > InputHistory::kHistory_s)
      throw InputError(fmt::format("learned model {}: a series of {} s, more than the {} s of past kept",
                                   model_ptr_->model_id, model_.series_span_s, InputHistory::kHistory_s));
  }

  std::optional<Call> observe(const Observation& o) override {
    const auto located = locator_.observe(o);
    const auto filtered = centring_ == Centring::kEkf ? ekf_.observe(o) : std::nullopt;
    const auto m = kinematics_.update(o);
    if (!m) {
      history_.clear();
      rising_ = false;
      return std::nullopt;
    }
    history_.add(*m, o.m.airspeed_m_s, o.z_m);
    if (history_.span_s() < kMinHistory_s) return std::nullopt;
    history_.summary(summary_);
    if (model_.kind == learning::DetectorKind::kConv) history_.series(series_, model_.series_span_s, model_.series_step_s);
    Call c;
    c.output = model_.output(summary_, series_);
    c.netto_m_s = summary_(static_cast<Eigen::Index>(SummaryInput::kNetto2s));
    rising_ = rising_ ? c.output >= model_.rising_off : c.output > model_.rising_on;
    c.verdict = rising_ ? learning::Verdict::kRising
                        : c.output < model_.sinking_below ? learning::Verdict::kSinking : learning::Verdict::kUncertain;
    // The EKF's centre, unless its radius sits at the least it may have: a thermal narrower
    // than its Gaussian can be (AP_Soaring keeps R >= 40 m), whose centre it then misplaces.
    const bool ekf_fits = filtered && filtered->thermal && filtered->thermal->radius_m > ekf_min_radius_m_ + 1.0;
    if (ekf_fits) {
      c.thermal = filtered->thermal;
    } else if (located && located->thermal) {
      c.thermal = located->thermal;
    }
    return c;
  }

  std::string id() const override {
    return fmt::format("learned({} {}, rising above {:.2f} until below {:.2f}, centring {})",
                       learning::detector_kind_name(model_.kind), model_ptr_->model_id, model_.rising_on, model_.rising_off,
                       centring_ == Centring::kEkf ? "ekf, else locator" : "locator");
  }

 private:
  static constexpr double kMinHistory_s = 4.0;  ///< before its first call
  std::shared_ptr<const learning::Model> model_ptr_;
  const learning::DetectorModel& model_;
  Kinematics kinematics_;
  LocatorDetector locator_;
  EkfDetector ekf_;
  double ekf_min_radius_m_;
  Centring centring_;
  InputHistory history_;
  Eigen::VectorXd summary_, series_;
  bool rising_ = false;
};

}  // namespace

double ThermalEkf::expected(double x_m, double y_m) const {
  const double dx = x_m - x_(2), dy = y_m - x_(3);
  return x_(0) * std::exp(-(dx * dx + dy * dy) / (x_(1) * x_(1)));
}

Eigen::RowVector4d ThermalEkf::jacobian(double x_m, double y_m) const {
  const double dx = x_m - x_(2), dy = y_m - x_(3);
  const double r2 = x_(1) * x_(1);
  const double d2 = dx * dx + dy * dy;
  const double e = std::exp(-d2 / r2);
  const double h = x_(0) * e;
  Eigen::RowVector4d j;
  j << e, h * 2.0 * d2 / (r2 * x_(1)), h * 2.0 * dx / r2, h * 2.0 * dy / r2;
  return j;
}

double ThermalEkf::step(double dt_s, double x_m, double y_m, double z_m_s, double drift_east_m, double drift_north_m) {
  x_(2) += drift_east_m;
  x_(3) += drift_north_m;
  p_ += q_ * dt_s;
  const Eigen::RowVector4d h = jacobian(x_m, y_m);
  const double s = (h * p_ * h.transpose())(0, 0) + r_;
  const Eigen::Vector4d k = p_ * h.transpose() / s;
  const double innovation = z_m_s - expected(x_m, y_m);
  x_ += k * innovation;
  p_ = (Matrix::Identity() - k * h) * p_;
  p_ = 0.5 * (p_ + p_.transpose()).eval();  // keep it symmetric against rounding
  return innovation;
}

namespace {

std::unique_ptr<Detector> make_neuron(const DetectorOptions& options, const SinkPolar*) {
  if (!options.model) throw InputError("the neuron detector needs a model checkpoint (--model)");
  if (options.model->detector)
    throw InputError(fmt::format("model {} is a learned detector: run it with --method learned", options.model->model_id));
  return std::make_unique<NeuronDetector>(std::make_shared<const learning::Model>(*options.model), options.certainty_tolerance);
}

std::unique_ptr<Detector> make_mlp(const DetectorOptions& options, const SinkPolar*) {
  if (!options.model || !options.model->classifier.mlp)
    throw InputError("the mlp detector needs a checkpoint with a hidden layer (a sweep with network { hidden_units: N })");
  return std::make_unique<NeuronDetector>(std::make_shared<const learning::Model>(*options.model), options.certainty_tolerance);
}

std::unique_ptr<Detector> make_learned(const DetectorOptions& options, const SinkPolar* polar) {
  if (!options.model || !options.model->detector)
    throw InputError("the learned detector needs a learned detector's checkpoint (--model, format version 3: made by a "
                     "detector-training sweep, see deploy/experiments/learned.textproto)");
  return std::make_unique<LearnedDetector>(std::make_shared<const learning::Model>(*options.model), *polar, options.locator,
                                           options.ekf, options.learned_centring);
}

}  // namespace

const std::vector<MethodEntry>& method_table() {
  static const std::vector<MethodEntry> table{
      {Method::kNeuron, "neuron", "the paper's network (needs --model: a sweep's model.pb)", true, false, make_neuron},
      {Method::kNetto, "netto", "low-passed netto against a threshold", false, true,
       [](const DetectorOptions& o, const SinkPolar* p) -> std::unique_ptr<Detector> {
         return std::make_unique<NettoDetector>(*p, o.netto);
       }},
      {Method::kEkf, "ekf", "ArduPilot's thermal EKF (AP_Soaring)", false, true,
       [](const DetectorOptions& o, const SinkPolar* p) -> std::unique_ptr<Detector> {
         return std::make_unique<EkfDetector>(*p, o.ekf);
       }},
      {Method::kLocator, "locator", "netto, with the lift's centre as a netto-weighted centroid of recent positions", false, true,
       [](const DetectorOptions& o, const SinkPolar* p) -> std::unique_ptr<Detector> {
         return std::make_unique<LocatorDetector>(*p, o.locator);
       }},
      {Method::kMlp, "mlp", "a network with a hidden layer (needs --model)", true, false, make_mlp},
      {Method::kLearned, "learned", "the learned detector (a detector-training sweep's model.pb)", true, true, make_learned},
  };
  return table;
}

namespace {

const MethodEntry& entry_of(Method m) {
  for (const auto& e : method_table())
    if (e.method == m) return e;
  throw InputError("unknown detector method");
}

}  // namespace

std::vector<std::string> method_names() {
  std::vector<std::string> out;
  for (const auto& e : method_table()) out.emplace_back(e.name);
  return out;
}

std::string method_list() {
  std::string out;
  for (const auto& e : method_table()) out += (out.empty() ? "" : ", ") + std::string(e.name);
  return out;
}

Method method_from_name(const std::string& name) {
  for (const auto& e : method_table())
    if (e.name == name) return e.method;
  throw InputError(fmt::format("--method {}: unknown; allowed: {}", name, method_list()));
}

bool method_needs_model(Method m) { return entry_of(m).needs_model; }

std::string method_name(Method m) {
  for (const auto& e : method_table())
    if (e.method == m) return e.name;
  return "?";
}

std::vector<Method> all_methods() { return {Method::kNeuron, Method::kNetto, Method::kEkf, Method::kLocator}; }

namespace {

/// A method whose "rising" calls wait for a Confirmation.
class ConfirmedDetector : public Detector {
 public:
  ConfirmedDetector(std::unique_ptr<Detector> inner, double confirm_s)
      : inner_(std::move(inner)), confirm_s_(confirm_s), confirmation_(confirm_s) {}
  std::optional<Call> observe(const Observation& o) override {
    auto c = inner_->observe(o);
    if (!c) {
      confirmation_.restart();
      return c;
    }
    const bool rising = c->verdict == learning::Verdict::kRising;
    if (!confirmation_.confirmed(o.t_s, rising) && rising) {
      c->verdict = learning::Verdict::kUncertain;
      if (c->thermalling) c->thermalling = false;
    }
    return c;
  }
  std::string id() const override { return fmt::format("{}, rising confirmed after {:g} s", inner_->id(), confirm_s_); }
  std::vector<std::string> missing_inputs() const override { return inner_->missing_inputs(); }
  std::size_t missing_count() const override { return inner_->missing_count(); }

 private:
  std::unique_ptr<Detector> inner_;
  double confirm_s_;
  Confirmation confirmation_;
};

}  // namespace

std::unique_ptr<Detector> make_detector(const DetectorOptions& options, const SinkPolar* polar_or_null) {
  const auto& e = entry_of(options.method);
  if (e.needs_polar && !polar_or_null)
    throw InputError(fmt::format("the {} detector needs the aircraft's sink polar", e.name));
  if (!(options.confirm_s >= 0.0 && options.confirm_s <= 600.0))
    throw InputError(fmt::format("a detector's confirmation time is {} s; allowed: 0 ... 600 s", options.confirm_s));
  auto d = e.make(options, polar_or_null);
  if (options.confirm_s > 0.0) return std::make_unique<ConfirmedDetector>(std::move(d), options.confirm_s);
  return d;
}

}  // namespace updraft::detection
