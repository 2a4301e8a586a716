#include "detection/detectors.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "util/error.h"
#include "util/units.h"
#include "support/polars.h"

using namespace updraft;
using namespace updraft::detection;
using learning::Verdict;

namespace {

using test::ask21;

/// Straight east at 25 m/s, 1 s apart, in air rising at w(t): the vario reads w - sink.
Observation straight(const SinkPolar& p, double t_s, double w_m_s) {
  Observation o;
  o.t_s = t_s;
  o.x_m = 25.0 * t_s;
  o.m.airspeed_m_s = 25.0;
  o.m.vertical_speed_m_s = w_m_s - p.sink_m_s(25.0);
  return o;
}

}  // namespace

TEST(NettoDetector, LowPassAndThresholdByHand) {
  const auto p = ask21();
  DetectorOptions options;
  options.method = Method::kNetto;
  options.netto = {0.5, 3.0};
  auto d = make_detector(options, p);
  // GIVEN still air, then from t = 2 s air rising at 1 m/s, 1 s steps, tau 3 s: the filter
  // moves 1/4 of the way each step: 0.25, 0.4375, 0.578 -> rising at the third step in lift.
  EXPECT_FALSE(d->observe(straight(p, 0, 0)));
  EXPECT_EQ(d->observe(straight(p, 1, 0))->verdict, Verdict::kUncertain);
  const auto c1 = d->observe(straight(p, 2, 1));
  EXPECT_NEAR(c1->netto_m_s, 0.25, 1e-9);
  EXPECT_EQ(c1->verdict, Verdict::kUncertain);
  EXPECT_NEAR(d->observe(straight(p, 3, 1))->netto_m_s, 0.4375, 1e-9);
  const auto c3 = d->observe(straight(p, 4, 1));
  EXPECT_NEAR(c3->netto_m_s, 1.0 - 0.75 * 0.75 * 0.75, 1e-9);
  EXPECT_EQ(c3->verdict, Verdict::kRising);
  EXPECT_NEAR(c3->output, std::tanh(c3->netto_m_s), 1e-12);
  // Sinking air at -2 m/s pulls it below -0.5.
  std::optional<Call> c;
  for (int t = 5; t < 12; ++t) c = d->observe(straight(p, t, -2));
  EXPECT_EQ(c->verdict, Verdict::kSinking);
  EXPECT_FALSE(c->thermal);
}

TEST(ConfirmedDetector, CallsRisingOnlyOnceTheMethodHasHeldItForTheConfirmationTime) {
  // GIVEN a netto detector (threshold 0.5 m/s, tau 3 s: "rising" from the third step in lift),
  // with and without a 5-s confirmation, over a gust (rising for 2 s), still air, then 20 s
  // of lift
  const auto p = ask21();
  DetectorOptions options;
  options.method = Method::kNetto;
  options.netto.threshold_m_s = 0.5;
  options.netto.tau_s = 3.0;
  auto plain = make_detector(options, p);
  options.confirm_s = 5.0;
  auto held = make_detector(options, p);
  EXPECT_NE(held->id().find("confirmed after 5 s"), std::string::npos) << held->id();
  const auto w = [](int t) { return t == 2 ? 3.0 : t >= 14 && t < 34 ? 2.0 : 0.0; };
  std::vector<int> plain_rising, held_rising;
  for (int t = 0; t < 40; ++t) {
    const auto a = plain->observe(straight(p, t, w(t)));
    const auto b = held->observe(straight(p, t, w(t)));
    ASSERT_EQ(a.has_value(), b.has_value());
    if (!a) continue;
    EXPECT_EQ(a->netto_m_s, b->netto_m_s);
    if (a->verdict == Verdict::kRising) plain_rising.push_back(t);
    if (b->verdict == Verdict::kRising) held_rising.push_back(t);
    // held back, a "rising" is "uncertain", never "sinking"
    if (a->verdict == Verdict::kRising && b->verdict != Verdict::kRising) {
      EXPECT_EQ(b->verdict, Verdict::kUncertain) << t;
    }
  }
  // THEN the plain one calls both episodes; the confirmed one only the long one, 5 s after
  // the plain one began it, and ends it when the plain one does
  ASSERT_FALSE(plain_rising.empty());
  ASSERT_FALSE(held_rising.empty());
  EXPECT_LT(plain_rising.front(), 10);
  const int long_start = *std::find_if(plain_rising.begin(), plain_rising.end(), [](int t) { return t >= 14; });
  EXPECT_EQ(held_rising.front(), long_start + 5);
  EXPECT_EQ(held_rising.back(), plain_rising.back());
  EXPECT_EQ(held_rising.size(), static_cast<std::size_t>(plain_rising.back() - long_start - 5 + 1));
  // AND a confirmation time out of range is refused, naming it
  options.confirm_s = -1.0;
  EXPECT_THROW(make_detector(options, p), InputError);
  options.confirm_s = std::nan("");
  EXPECT_THROW(make_detector(options, p), InputError);
}

TEST(ConfirmedDetector, AGapInTheCallsStartsTheWaitAgain) {
  // GIVEN lift from t = 10 s to 100 s, with no observation from 25 to 60 s (past the 30-s gap
  // after which a track starts again), netto with and without a 5-s confirmation
  const auto p = ask21();
  DetectorOptions options;
  options.method = Method::kNetto;
  options.netto.threshold_m_s = 0.5;
  options.netto.tau_s = 3.0;
  auto plain = make_detector(options, p);
  options.confirm_s = 5.0;
  auto held = make_detector(options, p);
  std::vector<int> plain_after, held_after;
  bool held_before = false;
  for (int t = 0; t < 100; ++t) {
    if (t > 24 && t < 60) continue;
    const double w = t >= 10 ? 2.0 : 0.0;
    const auto a = plain->observe(straight(p, t, w));
    const auto b = held->observe(straight(p, t, w));
    ASSERT_EQ(a.has_value(), b.has_value()) << t;
    if (!a) continue;
    if (t < 25) held_before |= b->verdict == Verdict::kRising;
    if (t >= 60 && a->verdict == Verdict::kRising) plain_after.push_back(t);
    if (t >= 60 && b->verdict == Verdict::kRising) held_after.push_back(t);
  }
  // THEN the episode before the gap is confirmed, and the one after it waits its 5 s afresh
  ASSERT_TRUE(held_before);
  ASSERT_FALSE(plain_after.empty());
  ASSERT_FALSE(held_after.empty());
  EXPECT_EQ(held_after.front(), plain_after.front() + 5);
}

TEST(ThermalEkf, JacobianMatchesFiniteDifferences) {
  ThermalEkf f({2.5, 70.0, 30.0, -20.0}, Eigen::Matrix4d::Identity(), Eigen::Matrix4d::Zero(), 0.2);
  const double ax = 75.0, ay = 10.0;
  const auto j = f.jacobian(ax, ay);
  for (int i = 0; i < 4; ++i) {
    ThermalEkf::Vector up = f.state(), down = f.state();
    const double h = 1e-5 * std::max(1.0, std::abs(up(i)));
    up(i) += h;
    down(i) -= h;
    ThermalEkf fu(up, Eigen::Matrix4d::Identity(), Eigen::Matrix4d::Zero(), 0.2);
    ThermalEkf fd(down, Eigen::Matrix4d::Identity(), Eigen::Matrix4d::Zero(), 0.2);
    EXPECT_NEAR(j(i), (fu.expected(ax, ay) - fd.expected(ax, ay)) / (2 * h), 1e-7) << "state " << i;
  }
}

TEST(ThermalEkf, OneUpdateShrinksTheMeasuredDirectionAsKalmanSays) {
  // For a scalar update, the variance along the measurement, H P H', becomes
  // H P H' r / (H P H' + r), and the state moves by K times the innovation.
  const Eigen::Matrix4d p0 = Eigen::Vector4d(0.0049, 400, 400, 400).asDiagonal();
  ThermalEkf f({2.0, 80.0, 50.0, 0.0}, p0, Eigen::Matrix4d::Zero(), 0.45 * 0.45);
  const auto h = f.jacobian(0.0, 0.0);
  const double before = (h * p0 * h.transpose())(0, 0);
  const double predicted = f.expected(0.0, 0.0);
  const double innovation = f.step(1.0, 0.0, 0.0, 1.0);
  EXPECT_NEAR(innovation, 1.0 - predicted, 1e-12);
  const double after = (h * f.covariance() * h.transpose())(0, 0);
  const double r = 0.45 * 0.45;
  EXPECT_NEAR(after, before * r / (before + r), 1e-9);
  const Eigen::Vector4d k = p0 * h.transpose() / (before + r);
  EXPECT_NEAR((f.state() - Eigen::Vector4d(2.0, 80.0, 50.0, 0.0) - k * innovation).norm(), 0.0, 1e-9);
}

TEST(ThermalEkf, PredictionAddsQTimesTheStepAndMovesTheCentreByTheDrift) {
  // GIVEN the aircraft 2 km from the estimated centre, where the Jacobian is ~0 (no update)
  const Eigen::Matrix4d p0 = Eigen::Vector4d(0.0049, 400, 400, 400).asDiagonal();
  const Eigen::Matrix4d q = Eigen::Vector4d(1e-6, 9e-4, 9e-4, 9e-4).asDiagonal();
  ThermalEkf f({2.0, 80.0, 0.0, 0.0}, p0, q, 0.45 * 0.45);
  // WHEN 2.5 s pass with the centre drifting 7.5 m east and 2.5 m north
  f.step(2.5, 2000.0, 0.0, 0.0, 7.5, 2.5);
  // THEN P grew by Q dt exactly and the centre moved by the drift
  EXPECT_NEAR((f.covariance() - (p0 + 2.5 * q)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(f.state()(2), 7.5, 1e-12);
  EXPECT_NEAR(f.state()(3), 2.5, 1e-12);
  EXPECT_NEAR(f.state()(0), 2.0, 1e-12);
}

TEST(EkfDetector, FollowsAThermalDriftingWithTheWind) {
  // GIVEN a Gaussian thermal W = 2.5 m/s, R = 100 m drifting east at 3 m/s, the aircraft
  // circling around the filter's estimate (as ArduSoar steers), the wind known
  const auto p = ask21();
  DetectorOptions options;
  options.method = Method::kEkf;
  const double v = 20.0, dt = 0.2, wind = 3.0, bank = options.ekf.circling_bank_rad;
  const double r = v * v / (kGravity_m_s2 * std::tan(bank));
  auto run = [&](bool tell_wind) {
    auto d = make_detector(options, p);
    double x = -100.0, y = 0.0, cx = 0.0, cy = 0.0, t = 0.0, err = 1e9;
    bool circling = false;
    for (int i = 0; i < 2500; ++i, t += dt) {
      const double xc = 100.0 + wind * t;  // the thermal's centre now
      Observation o;
      o.t_s = t;
      o.x_m = x;
      o.y_m = y;
      o.m.airspeed_m_s = v;
      o.m.vertical_speed_m_s = 2.5 * std::exp(-((x - xc) * (x - xc) + y * y) / 1e4) - p.sink_m_s(v, circling ? bank : 0.0, 1.0);
      if (tell_wind) {
        o.wind_east_m_s = wind;
        o.wind_north_m_s = 0.0;
      }
      const auto c = d->observe(o);
      if (c && c->thermalling && *c->thermalling && !circling) {
        circling = true;
        cx = x;
        cy = y - r;
      }
      if (c && c->thermal && circling) {
        cx = c->thermal->x_m;
        cy = c->thermal->y_m;
        if (t > 300) err = std::hypot(c->thermal->x_m - xc, c->thermal->y_m);
      }
      if (c && c->thermalling && !*c->thermalling && circling) break;  // left the thermal
      if (circling) {
        cx += wind * dt;
        const double ang = std::atan2(x - cx, y - cy) + v / r * dt;
        x = cx + r * std::sin(ang);
        y = cy + r * std::cos(ang);
      } else {
        x += (v + wind) * dt;
      }
    }
    return std::pair{t, err};
  };
  const auto [t_known, err_known] = run(true);
  // THEN with the wind known it stays with the thermal for the whole 500 s, within 20 m
  EXPECT_GT(t_known, 499.0);
  EXPECT_LT(err_known, 20.0);
}

TEST(EkfDetector, TriggersCentresAndLeavesAFadedThermal) {
  // GIVEN a Gaussian thermal W = 2.5 m/s, R = 100 m at (120, 40), netto measured exactly, an
  // aircraft flying east along y = 0 at 20 m/s that circles at 40 deg of bank (the
  // filter's own circle, r = 48.6 m) around the filter's estimate once it triggers (as
  // ArduSoar steers): the estimate must find the centre, and the filter must end
  // thermalling once the thermal has died (t = 200 s) and the climb turned to sink.
  const auto p = ask21();
  DetectorOptions options;
  options.method = Method::kEkf;
  auto d = make_detector(options, p);
  const double xc = 120.0, yc = 40.0, w0 = 2.5, r0 = 100.0, v = 20.0, dt = 0.2;
  const double bank = options.ekf.circling_bank_rad;
  const double r = v * v / (kGravity_m_s2 * std::tan(bank));
  auto air = [&](double x, double y, double t) {
    const double fade = t < 200.0 ? 1.0 : 0.0;
    return fade * w0 * std::exp(-((x - xc) * (x - xc) + (y - yc) * (y - yc)) / (r0 * r0));
  };
  double x = -200.0, y = 0.0, t = 0.0, heading = M_PI / 2;
  bool circling = false, left = false;
  double trigger_t = -1.0, error_m = 1e9, left_t = -1.0;
  double cx = 0.0, cy = 0.0;
  for (int i = 0; i < 3000 && !left; ++i, t += dt) {
    Observation o;
    o.t_s = t;
    o.x_m = x;
    o.y_m = y;
    o.m.airspeed_m_s = v;
    o.m.vertical_speed_m_s = air(x, y, t) - p.sink_m_s(v, circling ? bank : 0.0, 1.0);
    const auto c = d->observe(o);
    if (c && c->thermalling) {
      if (*c->thermalling && !circling) {
        circling = true;
        trigger_t = t;
        cx = x + r * std::cos(heading);  // centre of a right turn, r to the side
        cy = y - r * std::sin(heading);
      }
      if (!*c->thermalling && circling) {
        left = true;
        left_t = t;
      }
      if (c->thermal) {
        EXPECT_EQ(c->verdict, Verdict::kRising);
        if (t > 150.0 && t < 200.0) error_m = std::hypot(c->thermal->x_m - xc, c->thermal->y_m - yc);
        cx = c->thermal->x_m;  // the loiter point follows the estimate (ArduSoar)
        cy = c->thermal->y_m;
      }
    }
    if (circling && !left) {
      const double ang = std::atan2(x - cx, y - cy) + v / r * dt;
      x = cx + r * std::sin(ang);
      y = cy + r * std::cos(ang);
      heading = ang + M_PI / 2;
    } else {
      x += v * dt;
    }
  }
  // Triggered on the way in: low-passed netto above 0.7 m/s before passing the centre.
  EXPECT_GT(trigger_t, 0.0);
  EXPECT_LT(trigger_t, (xc + 200.0) / v);
  EXPECT_LT(error_m, 10.0) << "centre error late in the thermal's life";
  EXPECT_GT(left_t, 200.0) << "left a living thermal";
  EXPECT_LT(left_t, 260.0) << "stayed long after the thermal died";
}

TEST(LocatorDetector, OlderLiftCountsLessAndDriftsWithTheWind) {
  // GIVEN a circle flown at 0.5 s steps in sinking air but for two instants of 1 m/s lift,
  // 20 s apart, recency 20 s: weights exp(-20/20) and 1, so the centroid sits
  // f = 1 / (1 + e^-1) = 0.731 of the way from the older point to the newer
  const auto p = ask21();
  DetectorOptions options;
  options.method = Method::kLocator;
  options.locator.min_points = 2;
  const double v = 20.0, r = 60.0, w = v / r, dt = 0.5;
  const double bank = std::atan(v * v / (r * kGravity_m_s2));
  auto fly = [&](double wind) {
    auto d = make_detector(options, p);
    std::optional<Call> c;
    for (int i = 0; i <= 42; ++i) {  // lift at i = 2 (t = 1 s) and i = 42 (t = 21 s)
      Observation o;
      o.t_s = dt * i;
      o.x_m = r * std::sin(w * o.t_s);
      o.y_m = r * std::cos(w * o.t_s);
      o.m.airspeed_m_s = v;
      const double lift = (i == 2 || i == 42) ? 1.0 : -0.5;
      o.m.vertical_speed_m_s = lift - p.sink_m_s(v, bank, 1.0);
      o.wind_east_m_s = wind;
      o.wind_north_m_s = 0.0;
      c = d->observe(o);
    }
    return c;
  };
  const double xa = r * std::sin(w * 1.0), ya = r * std::cos(w * 1.0);
  const double xb = r * std::sin(w * 21.0), yb = r * std::cos(w * 21.0);
  const double f = 1.0 / (1.0 + std::exp(-1.0));
  const auto c = fly(0.0);
  ASSERT_TRUE(c && c->thermal);
  EXPECT_NEAR(c->thermal->x_m, xa + f * (xb - xa), 1e-6);
  EXPECT_NEAR(c->thermal->y_m, ya + f * (yb - ya), 1e-6);
  // WHEN the air moves east at 2 m/s: the older lift has drifted 40 m east by then
  const auto cw = fly(2.0);
  ASSERT_TRUE(cw && cw->thermal);
  EXPECT_NEAR(cw->thermal->x_m, (xa + 40.0) + f * (xb - xa - 40.0), 1e-6);
  EXPECT_NEAR(cw->thermal->y_m, ya + f * (yb - ya), 1e-6);
}

TEST(LocatorDetector, WeightsPositionsByLiftAndRecency) {
  // GIVEN circling points at the same instant... two lifting points at x = 0 (1 m/s) and
  // x = 40 (3 m/s), equal age: the centroid is (1*0 + 3*40) / 4 = 30. Build it from a
  // circle flown in a field whose lift grows eastward, and check the estimate lies east.
  const auto p = ask21();
  DetectorOptions options;
  options.method = Method::kLocator;
  options.locator.recency_s = 1e9;  // no decay: pure lift weighting
  auto d = make_detector(options, p);
  const double v = 20.0, r = 60.0, dt = 0.5;
  const double bank = std::atan(v * v / (r * 9.80665));
  std::optional<Call> c;
  double sw = 0.0, sx = 0.0, sy = 0.0;
  for (int i = 0; i < 40; ++i) {  // 20 s: 1.06 turns; lift = 1 + x / 60 (0 ... 2 m/s)
    const double ang = v / r * dt * i;
    Observation o;
    o.t_s = dt * i;
    o.x_m = r * std::sin(ang);
    o.y_m = r * std::cos(ang);
    o.m.airspeed_m_s = v;
    const double lift = 1.0 + o.x_m / 60.0;
    o.m.vertical_speed_m_s = lift - p.sink_m_s(v, bank, 1.0);
    c = d->observe(o);
    if (i >= 2 && lift > 0.0) {  // the second observation has no turn rate yet: straight
      sw += lift;
      sx += lift * o.x_m;
      sy += lift * o.y_m;
    }
  }
  ASSERT_TRUE(c && c->thermal);
  EXPECT_NEAR(c->thermal->x_m, sx / sw, 1e-6);
  EXPECT_NEAR(c->thermal->y_m, sy / sw, 1e-6);
  EXPECT_GT(c->thermal->x_m, 10.0);
  EXPECT_FALSE(c->thermal->covariance);
}

TEST(NeuronDetector, RunsOnWhatThereIsAndSaysWhatIsMissing) {
  learning::Model model;
  model.model_id = "m-test";
  model.classifier.spec.features = {learning::Feature::kVerticalSpeed, learning::Feature::kAngleOfAttack};
  model.classifier.spec.window = 2;
  model.classifier.scaling.mean = Eigen::Vector4d(0.0, 0.05, 0.0, 0.05);
  model.classifier.scaling.scale = Eigen::Vector4d(1.0, 1.0, 1.0, 1.0);
  model.classifier.neuron = learning::TanhNeuron(Eigen::Vector4d(0.5, 10.0, 1.0, 10.0), 0.1);
  DetectorOptions options;
  options.method = Method::kNeuron;
  options.model = model;
  auto d = make_detector(options, ask21());
  Observation o;
  o.m.vertical_speed_m_s = 0.2;
  o.m.alpha_rad = kNotMeasured;
  EXPECT_FALSE(d->observe(o));
  o.t_s = 1.0;
  o.m.vertical_speed_m_s = 0.6;
  const auto c = d->observe(o);
  ASSERT_TRUE(c);
  // Alpha set to its mean scales to 0: output = tanh(0.5 * 0.2 + 1.0 * 0.6 + 0.1)
  EXPECT_NEAR(c->output, std::tanh(0.8), 1e-12);
  EXPECT_EQ(d->missing_inputs(), std::vector<std::string>{learning::feature_name(learning::Feature::kAngleOfAttack)});
  EXPECT_EQ(d->id(), "m-test");
}

TEST(Detectors, MethodsByName) {
  for (Method m : all_methods()) EXPECT_EQ(method_from_name(method_name(m)), m);
  try {
    method_from_name("magic");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("allowed: neuron, netto, ekf, locator, mlp"), std::string::npos);
  }
  EXPECT_EQ(method_from_name("mlp"), Method::kMlp);
  DetectorOptions mlp;
  mlp.method = Method::kMlp;
  mlp.model = learning::Model{};  // a single-neuron checkpoint
  EXPECT_THROW(make_detector(mlp, nullptr), InputError);
  DetectorOptions neuron;
  neuron.method = Method::kNeuron;
  EXPECT_THROW(make_detector(neuron, ask21()), InputError);
}

TEST(Detectors, TheMethodTableIsWhatNamesModelsAndPolarsAreReadFrom) {
  // Every row's name round-trips, each name once, in the table's order for the CLI's lists.
  const auto& table = method_table();
  ASSERT_EQ(table.size(), 6u);
  std::vector<std::string> names;
  for (const auto& e : table) {
    EXPECT_EQ(method_from_name(e.name), e.method) << e.name;
    EXPECT_EQ(method_name(e.method), e.name);
    EXPECT_EQ(method_needs_model(e.method), e.needs_model) << e.name;
    names.emplace_back(e.name);
  }
  EXPECT_EQ(method_names(), names);
  EXPECT_EQ(method_list(), "neuron, netto, ekf, locator, mlp, learned");
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size());
  // A row that needs the polar is refused without one, naming the method; one that does not
  // makes its detector from the options alone.
  for (const auto& e : table) {
    if (!e.needs_polar) continue;
    DetectorOptions o;
    o.method = e.method;
    try {
      make_detector(o, nullptr);
      ADD_FAILURE() << e.name << " made without a polar";
    } catch (const InputError& err) {
      EXPECT_EQ(std::string(err.what()), std::string("the ") + e.name + " detector needs the aircraft's sink polar");
    }
  }
  for (Method m : {Method::kNetto, Method::kEkf, Method::kLocator}) {
    DetectorOptions o;
    o.method = m;
    const auto d = make_detector(o, ask21());
    ASSERT_TRUE(d);
    EXPECT_EQ(d->id().rfind(method_name(m) + "(", 0), 0u) << d->id();
  }
}
