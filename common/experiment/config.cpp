#include "experiment/config.h"

#include <fmt/format.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <regex>
#include <set>
#include <sstream>

#include "detection/aircraft_class.h"
#include "util/error.h"
#include "util/text_file.h"
#include "util/units.h"

namespace updraft::experiment {
namespace {

namespace gpb = google::protobuf;

class CollectFirstError : public gpb::io::ErrorCollector {
 public:
  void AddError(int line, gpb::io::ColumnNumber column, const std::string& message) override {
    if (first.empty()) first = fmt::format("{}:{}: {}", line + 1, column + 1, message);
  }
  void AddWarning(int, gpb::io::ColumnNumber, const std::string&) override {}
  std::string first;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Validation of one message: looks fields up by name, knows their line in the file.
class Checker {
 public:
  Checker(gpb::Message* msg, const gpb::TextFormat::ParseInfoTree* tree, std::string source, std::string prefix)
      : msg_(msg), tree_(tree), source_(std::move(source)), prefix_(std::move(prefix)) {}

  Checker nested(const std::string& field) const {
    const auto* fd = descriptor(field);
    const auto* sub_tree = tree_ ? tree_->GetTreeForNested(fd, -1) : nullptr;
    return Checker(msg_->GetReflection()->MutableMessage(msg_, fd), sub_tree, source_, prefix_ + field + ".");
  }

  /// Where the message's own fields start, for "missing" messages.
  std::string where(const std::string& field) const {
    if (tree_) {
      const auto loc = tree_->GetLocation(descriptor(field), descriptor(field)->is_repeated() ? 0 : -1);
      if (loc.line >= 0) return fmt::format("{}:{}", source_, loc.line + 1);
    }
    return source_;
  }

  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(fmt::format("{}: {}{}: {}", where(field), prefix_, field, what));
  }

  bool has(const std::string& field) const {
    const auto* fd = descriptor(field);
    return fd->is_repeated() ? msg_->GetReflection()->FieldSize(*msg_, fd) > 0
                             : msg_->GetReflection()->HasField(*msg_, fd);
  }

  /// A double in [lo, hi] (open ends where lo_open / hi_open), required unless `fallback`.
  double number(const std::string& field, double lo, double hi, const std::string& unit,
                std::optional<double> fallback = std::nullopt, bool lo_open = false, bool hi_open = false) {
    const auto* fd = descriptor(field);
    const auto* r = msg_->GetReflection();
    const std::string range = fmt::format("{}{}, {}{}{}", lo_open ? "(" : "[", lo, hi, hi_open ? ")" : "]",
                                          unit.empty() ? "" : " " + unit);
    if (!r->HasField(*msg_, fd)) {
      if (!fallback) fail(field, fmt::format("missing; required, allowed {}", range));
      set_number(fd, *fallback);
      return *fallback;
    }
    const double v = get_number(fd);
    const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    if (!ok) fail(field, fmt::format("{} is out of range; allowed {}", v, range));
    return v;
  }

  std::string text(const std::string& field, std::optional<std::string> fallback = std::nullopt) {
    const auto* fd = descriptor(field);
    const auto* r = msg_->GetReflection();
    if (!r->HasField(*msg_, fd) || r->GetString(*msg_, fd).empty()) {
      if (!fallback) fail(field, "missing; a non-empty string is required");
      r->SetString(msg_, fd, *fallback);
    }
    return r->GetString(*msg_, fd);
  }

  /// An enum field, if set, holds one of its enum's values (proto3 lets any number through).
  void known_enum(const std::string& field) const {
    const auto* fd = descriptor(field);
    const auto* r = msg_->GetReflection();
    if (!r->HasField(*msg_, fd)) return;
    const int v = r->GetEnumValue(*msg_, fd);
    if (fd->enum_type()->FindValueByNumber(v)) return;
    std::string names;
    for (int i = 0; i < fd->enum_type()->value_count(); ++i)
      names += (i ? ", " : "") + fd->enum_type()->value(i)->name();
    fail(field, fmt::format("{} is not one of {}", v, names));
  }

  void require_message(const std::string& field) const {
    if (!msg_->GetReflection()->HasField(*msg_, descriptor(field))) {
      fail(field, fmt::format("missing; the {} {{ ... }} block is required", field));
    }
  }

 private:
  const gpb::FieldDescriptor* descriptor(const std::string& field) const {
    const auto* fd = msg_->GetDescriptor()->FindFieldByName(field);
    if (!fd) throw std::logic_error("no field " + prefix_ + field);
    return fd;
  }
  double get_number(const gpb::FieldDescriptor* fd) const {
    const auto* r = msg_->GetReflection();
    switch (fd->cpp_type()) {
      case gpb::FieldDescriptor::CPPTYPE_DOUBLE: return r->GetDouble(*msg_, fd);
      case gpb::FieldDescriptor::CPPTYPE_UINT32: return r->GetUInt32(*msg_, fd);
      case gpb::FieldDescriptor::CPPTYPE_UINT64: return static_cast<double>(r->GetUInt64(*msg_, fd));
      default: throw std::logic_error("not a number field: " + fd->full_name());
    }
  }
  void set_number(const gpb::FieldDescriptor* fd, double v) {
    const auto* r = msg_->GetReflection();
    switch (fd->cpp_type()) {
      case gpb::FieldDescriptor::CPPTYPE_DOUBLE: r->SetDouble(msg_, fd, v); break;
      case gpb::FieldDescriptor::CPPTYPE_UINT32: r->SetUInt32(msg_, fd, static_cast<std::uint32_t>(v)); break;
      case gpb::FieldDescriptor::CPPTYPE_UINT64: r->SetUInt64(msg_, fd, static_cast<std::uint64_t>(v)); break;
      default: throw std::logic_error("not a number field: " + fd->full_name());
    }
  }

  gpb::Message* msg_;
  const gpb::TextFormat::ParseInfoTree* tree_;
  std::string source_;
  std::string prefix_;
};

}  // namespace

namespace {

/// The learned block: its training settings, and each source's scenario (an experiment file
/// that is no detector-training experiment itself) with glider types the simulator knows.
void check_learned(Checker lc, ExperimentSpec& spec, const std::string& base_dir) {
  auto* l = spec.proto.mutable_learned();
  lc.known_enum("model");
  lc.number("hidden_units", 1, 256, "units", 12.0);
  lc.number("conv_filters", 1, 64, "filters", 6.0);
  const double span = lc.number("series_span_s", 4, 40, "s", 32.0);
  lc.number("conv_kernel_s", 1, span, "s (within series_span_s)", 6.0);
  lc.number("conv_pools", 1, 16, "segments", 4.0);
  lc.number("label_w_m_s", -5, 10, "m/s", 0.5);
  lc.number("epochs", 1, 1000, "", 6.0);
  lc.number("learning_rate", 0, 1, "", 0.01, true);
  lc.number("rising_fraction", 0, 1, "", 0.5, true, true);
  lc.number("max_samples", 100, 5e6, "samples", 40000.0);
  lc.number("polar_error", 0, 0.5, "(a share of the sink)", 0.1);
  lc.number("false_alarm_cost_s", 0, 3600, "s", 30.0);
  lc.number("miss_cost_s", 0, 36000, "s", 300.0);
  lc.number("delay_cost", 0, 1000, "(seconds lost per second of delay)", 10.0);
  lc.number("sink_cost", 0, 1000, "(seconds lost per second of \"rising\" in air that does not rise)", 1.0);
  if (!l->has_turn_inputs()) l->set_turn_inputs(true);
  if (l->source_size() == 0) lc.fail("source", "missing; at least one source of training flights (a scenario file)");
  for (int i = 0; i < l->source_size(); ++i) {
    auto* src = l->mutable_source(i);
    Checker sc(src, nullptr, spec.source, fmt::format("learned.source[{}].", i));
    const std::string scenario = sc.text("scenario");
    std::filesystem::path path(scenario);
    if (path.is_relative()) path = std::filesystem::path(base_dir) / path;
    const std::string resolved = path.lexically_normal().string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(resolved, ec))
      sc.fail("scenario", fmt::format("'{}' is not a readable file", resolved));
    const auto scenario_spec = load_experiment(resolved);
    if (scenario_spec.learned())
      sc.fail("scenario", fmt::format("'{}' trains a detector itself; a source is a scenario to fly", resolved));
    if (!src->has_igc()) src->set_igc(true);
    sc.number("tas_fraction", 0, 1, "", 0.5);
    sc.number("flights", 1, 10000, "flights", 8.0);
    sc.number("validation_flights", 1, 10000, "flights", 4.0);
    sc.number("turbulence_sigma_max_m_s", scenario_spec.proto.live().turbulence_sigma_m_s(), 10,
              "m/s (at least the scenario's turbulence_sigma_m_s)", scenario_spec.proto.live().turbulence_sigma_m_s());
    sc.number("vario_noise_max_m_s", 0.1, 5, "m/s", 0.1);
    if (src->has_swing_max_m_s()) sc.number("swing_max_m_s", 0, 5, "m/s");
    for (int k = 0; k < src->fix_interval_s_size(); ++k) {
      const double v = src->fix_interval_s(k);
      if (!(v >= scenario_spec.proto.live().step_s() && v <= 60.0))
        sc.fail("fix_interval_s", fmt::format("{} s is out of range; allowed {} (the scenario's step) ... 60 s", v,
                                              scenario_spec.proto.live().step_s()));
      if (src->igc() && std::abs(v - std::round(v)) > 1e-9)
        sc.fail("fix_interval_s", fmt::format("{} s: an IGC log's fixes are whole seconds apart", v));
    }
    for (const auto& t : src->glider_type()) {
      try {
        (void)detection::glider_type(t, scenario_spec.aircraft);
      } catch (const InputError& e) {
        sc.fail("glider_type", e.what());
      }
    }
    spec.learned_scenarios.push_back(resolved);
  }
}

}  // namespace

std::vector<double> make_grid(double min, double max, double step, const std::string& what) {
  const double span = (max - min) / step;
  const double n_steps = std::round(span);
  if (std::abs(span - n_steps) > 1e-6) {
    throw InputError(fmt::format("{}: ({} - {}) is not a whole number of steps of {}", what, max, min, step));
  }
  if (n_steps > 1e6) throw InputError(fmt::format("{}: {} points, at most 1000001 allowed", what, n_steps + 1));
  std::vector<double> grid;
  for (long i = 0; i <= static_cast<long>(n_steps); ++i) {
    // Multiply, not accumulate, and snap to 1e-9 so printed values are clean.
    grid.push_back(std::round((min + static_cast<double>(i) * step) * 1e9) / 1e9);
  }
  return grid;
}

namespace {

/// The aircraft and its polar file (relative to `base_dir`).
void check_aircraft(Checker& top, ExperimentSpec& spec, const std::string& base_dir) {
  // Aircraft and its polar.
  Checker ac = top.nested("aircraft");
  const std::string polar_file = ac.text("polar_file");
  const double mass_kg = ac.number("mass_kg", 0, 1e5, "kg", std::nullopt, true);
  const double area_m2 = ac.number("wing_area_m2", 0, 1e4, "m^2", std::nullopt, true);
  const double chord_m = ac.number("chord_m", 0, 100, "m", std::nullopt, true);
  const double span_m = ac.number("span_m", 0, 500, "m", std::nullopt, true);
  const double e = ac.number("span_efficiency", 0, 1, "", 0.9, true);
  const double cd0 = ac.number("parasite_drag_coefficient", 0, 1, "", 0.0);
  const double incidence_deg = ac.number("wing_incidence_deg", -20, 20, "deg", 0.0);
  const std::string aircraft_name = ac.text("name", std::string("aircraft"));
  std::filesystem::path polar_path(polar_file);
  if (polar_path.is_relative()) polar_path = std::filesystem::path(base_dir) / polar_path;
  spec.polar_path = polar_path.lexically_normal().string();
  // The non-throwing form: a name the file system refuses (too long, say) is an input
  // error, not an exception escaping the reader (found by fuzzing).
  std::error_code ec;
  if (!std::filesystem::is_regular_file(spec.polar_path, ec)) {
    ac.fail("polar_file", fmt::format("'{}' is not a readable file{}", spec.polar_path, ec ? " (" + ec.message() + ")" : ""));
  }
  const auto table = physics::read_polar_file(spec.polar_path);
  const double aspect_ratio = span_m * span_m / area_m2;
  spec.aircraft = physics::Aircraft{aircraft_name, mass_kg, area_m2, chord_m, span_m, deg_to_rad(incidence_deg),
                                    physics::Polar(physics::finite_wing(table, aspect_ratio, e), cd0)};
}

/// The air, sensors, features, network and training blocks of the paper's experiment.
void check_model_blocks(Checker& top, ExperimentSpec& spec) {
  // Air.
  Checker air = top.nested("air");
  air.number("altitude_m", 0, 11000, "m", 0.0);
  air.number("wind_along_track_m_s", -50, 50, "m/s", 0.0);

  // Sensors.
  Checker sn = top.nested("sensors");
  spec.noise.airspeed_m_s = sn.number("airspeed_noise_m_s", 0, 10, "m/s", 0.0);
  spec.noise.ground_speed_m_s = sn.number("ground_speed_noise_m_s", 0, 10, "m/s", 0.0);
  spec.noise.vertical_speed_m_s = sn.number("vertical_speed_noise_m_s", 0, 10, "m/s", 0.0);
  spec.noise.alpha_rad = deg_to_rad(sn.number("alpha_noise_deg", 0, 10, "deg", 0.0));

  // Features.
  Checker ft = top.nested("features");
  if (!ft.has("feature")) ft.fail("feature", "missing; list at least one of the Feature names in idl/experiment.proto");
  std::set<int> seen;
  for (int f : spec.proto.features().feature()) {
    if (f < config::AIRSPEED || f > config::FLIGHT_PATH_ANGLE) {
      ft.fail("feature", fmt::format("{} is not a usable feature (AIRSPEED ... FLIGHT_PATH_ANGLE)", f));
    }
    if (!seen.insert(f).second) ft.fail("feature", fmt::format("{} is listed twice", config::Feature_Name(f)));
    spec.features.features.push_back(static_cast<learning::Feature>(f));
  }
  spec.features.window = static_cast<unsigned>(ft.number("window", 1, learning::kMaxWindow, "samples"));

  Checker nw = top.nested("network");
  nw.number("init_weight_range", 0, 10, "", std::nullopt, true);
  nw.number("hidden_units", 0, 256, "units", 0.0);
  nw.known_enum("input_scaling");
  nw.known_enum("init");
  if (spec.proto.network().init() == config::Network::ZERO && spec.proto.network().hidden_units() > 0)
    nw.fail("init", "ZERO leaves every hidden unit the same for ever (they get the same updates); use it with the "
                    "single neuron only (hidden_units 0)");

  // Training.
  Checker tr = top.nested("training");
  tr.number("dataset_size", 1, 1e7, "samples");
  tr.number("epochs", 1, 1e6, "");
  tr.number("learning_rate", 0, 10, "", std::nullopt, true);
  const double w_min = tr.number("w_min_m_s", -50, 50, "m/s");
  const double w_max = tr.number("w_max_m_s", -50, 50, "m/s");
  if (!(w_max > w_min)) tr.fail("w_max_m_s", fmt::format("{} must be greater than w_min_m_s {}", w_max, w_min));
  tr.known_enum("w_distribution");
  tr.known_enum("sample_order");
  if (spec.proto.training().w_distribution() == config::Training::NORMAL) {
    tr.number("w_mean_m_s", w_min, w_max, "m/s (within w_min_m_s ... w_max_m_s)", 0.5 * (w_min + w_max));
    tr.number("w_sd_m_s", 0, 50, "m/s", 0.25 * (w_max - w_min), true);
  } else {
    for (const char* f : {"w_mean_m_s", "w_sd_m_s"})
      if (tr.has(f)) tr.fail(f, "is for w_distribution: NORMAL only");
  }
}

/// The sweep's grids, each alpha inside the polar and giving a steady glide.
void check_sweep(Checker& top, ExperimentSpec& spec) {
  // Sweep.
  Checker sw = top.nested("sweep");
  const double a_min = sw.number("alpha_min_deg", -90, 90, "deg");
  const double a_max = sw.number("alpha_max_deg", -90, 90, "deg");
  const double a_step = sw.number("alpha_step_deg", 0, 90, "deg", std::nullopt, true);
  if (a_max < a_min) sw.fail("alpha_max_deg", fmt::format("{} is below alpha_min_deg {}", a_max, a_min));
  const double we_min = sw.number("w_eval_min_m_s", -50, 50, "m/s");
  const double we_max = sw.number("w_eval_max_m_s", -50, 50, "m/s");
  const double we_step = sw.number("w_eval_step_m_s", 0, 50, "m/s", std::nullopt, true);
  if (we_max < we_min) sw.fail("w_eval_max_m_s", fmt::format("{} is below w_eval_min_m_s {}", we_max, we_min));
  sw.number("runs", 1, 1e6, "");
  if (!sw.has("seed")) sw.fail("seed", "missing; required, any unsigned 64-bit integer");
  sw.number("certainty_tolerance", 0, 1, "", 0.05, true, true);
  sw.number("misclassification_threshold", 0, 1, "", 0.05, false, true);
  if (sw.has("control_noise_draws")) sw.number("control_noise_draws", 1, 1000, "draws");  // unset: 1 (the bytes of old sweeps stay)
  sw.known_enum("zone_definition");
  try {
    spec.alpha_deg = make_grid(a_min, a_max, a_step, "alpha grid");
  } catch (const InputError& e2) {
    sw.fail("alpha_step_deg", e2.what());
  }
  try {
    spec.w_eval_m_s = make_grid(we_min, we_max, we_step, "w evaluation grid");
  } catch (const InputError& e2) {
    sw.fail("w_eval_step_m_s", e2.what());
  }

  if (spec.proto.has_learned() && spec.alpha_deg.size() != 1)
    sw.fail("alpha_max_deg", fmt::format("a detector-training experiment (learned block) has one alpha, not {} "
                                         "(alpha_min_deg = alpha_max_deg): its runs are models",
                                         spec.alpha_deg.size()));
  // Every alpha of the grid must lie inside the polar and give a steady glide.
  for (double a_deg : spec.alpha_deg) {
    const double a_rad = deg_to_rad(a_deg);
    if (!spec.aircraft.covers(a_rad)) {
      sw.fail(a_deg == a_min ? "alpha_min_deg" : "alpha_max_deg",
              fmt::format("alpha {} deg is outside the polar of {} (aircraft alpha {:.2f} ... {:.2f} deg)", a_deg,
                          spec.polar_path, rad_to_deg(spec.aircraft.min_alpha_rad()),
                          rad_to_deg(spec.aircraft.max_alpha_rad())));
    }
    if (!(spec.aircraft.lift_coefficient(a_rad) > 0.0)) {
      sw.fail("alpha_min_deg", fmt::format("alpha {} deg gives CL {:.4f} <= 0: no steady glide", a_deg,
                                           spec.aircraft.lift_coefficient(a_rad)));
    }
  }
}

/// The live block, always filled in (its defaults), so that any experiment can be flown live.
void check_live(Checker& top, ExperimentSpec& spec, const std::string& source) {
  // Live mode: always filled in (defaults), so that any experiment can be flown live.
  Checker lv = top.nested("live");
  auto* live = spec.proto.mutable_live();
  if (live->thermal_model() == config::Live::THERMAL_MODEL_UNSPECIFIED) live->set_thermal_model(config::Live::ALLEN);
  lv.number("random_thermals", 0, 1000, "", 8.0);
  lv.number("field_half_width_m", 0, 1e5, "m", 3000.0, true);
  lv.number("convective_velocity_m_s", 0, 10, "m/s", 2.5, true);
  const double zi_m = lv.number("layer_depth_m", 100, 5000, "m", 1400.0);
  lv.number("wind_east_m_s", -30, 30, "m/s", 0.0);
  lv.number("wind_north_m_s", -30, 30, "m/s", 0.0);
  const double z0_m = lv.number("start_altitude_m", 0, 5000, "m", 600.0, true);
  if (live->thermal_model() == config::Live::ALLEN && z0_m >= zi_m) {
    lv.fail("start_altitude_m", fmt::format("{} m is not below layer_depth_m {} m (no Allen updrafts up there)", z0_m, zi_m));
  }
  lv.number("step_s", 0.001, 10, "s", 0.1);
  lv.number("duration_s", 0, 86400, "s", 300.0, true);
  lv.number("real_time_factor", 0, 1000, "(0 = as fast as possible)", 0.0);
  if (!lv.has("seed")) live->set_seed(spec.proto.sweep().seed());
  lv.number("core_threshold_m_s", 0, 20, "m/s", 1.0, true);
  lv.number("glider_spacing_m", 0, 1e4, "m", 200.0);
  lv.number("turbulence_sigma_m_s", 0, 10, "m/s", 0.0);
  lv.number("turbulence_length_m", 1, 1e5, "m", 533.0, true);
  lv.number("circling_bank_deg", 5, 60, "deg", 40.0, true);
  lv.number("min_circling_s", 0, 3600, "s", 30.0);
  lv.number("exit_after_s", 0, 3600, "s", 20.0);
  lv.number("bubble_period_s", 0, 86400, "s (0 = columns)", 0.0);
  lv.number("bubble_depth_m", 10, 5000, "m", 400.0);
  lv.number("twin_spacing_radii", 0, 100, "radii (0 = none)", 0.0);
  lv.number("start_spread_m", 0, 1e5, "m", 0.0);
  if (live->route_size() == 0) {
    auto* a = live->add_route();
    a->set_heading_deg(90);
    a->set_length_m(2000);
    auto* b = live->add_route();
    b->set_bank_deg(30);
    b->set_turns(2);
    auto* c = live->add_route();
    c->set_heading_deg(0);
    c->set_length_m(2000);
  }
  for (int i = 0; i < live->route_size(); ++i) {
    auto* leg = live->mutable_route(i);
    Checker lc(leg, nullptr, source, fmt::format("live.route[{}].", i));
    const double bank = lc.number("bank_deg", -60, 60, "deg", 0.0);
    if (bank == 0.0) {
      lc.number("heading_deg", -360, 360, "deg", 0.0);
      lc.number("length_m", 0, 1e5, "m", std::nullopt, true);
    } else {
      lc.number("turns", 0, 100, "", std::nullopt, true);
    }
  }
  for (int i = 0; i < live->thermal_size(); ++i) {
    Checker tc(live->mutable_thermal(i), nullptr, source, fmt::format("live.thermal[{}].", i));
    tc.number("x_m", -1e5, 1e5, "m");
    tc.number("y_m", -1e5, 1e5, "m");
    tc.number("strength", 0, 20, "", std::nullopt, true);
    tc.number("radius", 0, 5000, "", std::nullopt, true);
  }
}

}  // namespace

double ExperimentSpec::alpha_rad(std::size_t i) const { return deg_to_rad(alpha_deg.at(i)); }

ExperimentSpec parse_experiment(const std::string& text, const std::string& source, const std::string& base_dir) {
  ExperimentSpec spec;
  spec.source = source;
  gpb::TextFormat::Parser parser;
  CollectFirstError errors;
  gpb::TextFormat::ParseInfoTree tree;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &spec.proto)) {
    throw InputError(fmt::format("{}:{}", source, errors.first.empty() ? " parse error" : errors.first));
  }

  Checker top(&spec.proto, &tree, source, "");
  const std::string name = top.text("name");
  if (!std::regex_match(name, std::regex("[A-Za-z0-9_.-]+"))) {
    top.fail("name", fmt::format("'{}' may hold only letters, digits, '_', '.', '-' (it names the output folder)", name));
  }
  for (const char* block : {"aircraft", "features", "training", "sweep", "network"}) top.require_message(block);

  check_aircraft(top, spec, base_dir);
  check_model_blocks(top, spec);
  check_sweep(top, spec);
  if (spec.proto.has_learned()) check_learned(top.nested("learned"), spec, base_dir);
  check_live(top, spec, source);
  return spec;
}

std::optional<std::string> parse_text_format(const std::string& text, gpb::Message& message) {
  gpb::TextFormat::Parser parser;
  CollectFirstError errors;
  parser.RecordErrorsTo(&errors);
  if (parser.ParseFromString(text, &message)) return std::nullopt;
  return errors.first.empty() ? std::string("does not parse") : errors.first;
}

ExperimentSpec load_experiment(const std::string& path) {
  const std::string text = read_text_file(path, "experiment file");
  const auto base = std::filesystem::path(path).parent_path().string();
  return parse_experiment(text, path, base.empty() ? "." : base);
}

}  // namespace updraft::experiment
