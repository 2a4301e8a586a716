#include "experiment/detector_settings.h"

#include <fmt/format.h>
#include <google/protobuf/text_format.h>

#include <cmath>
#include <fstream>

#include "experiment/config.h"
#include "util/error.h"
#include "util/text_file.h"

namespace updraft::experiment {

namespace {

/// Which fields a method's kind takes.
enum class Kind { kNetto, kEkf, kOutput, kOther };

Kind kind_of(detection::Method m) {
  switch (m) {
    case detection::Method::kNetto:
    case detection::Method::kLocator:
      return Kind::kNetto;
    case detection::Method::kEkf:
      return Kind::kEkf;
    case detection::Method::kLearned:
      return Kind::kOutput;
    default:
      return Kind::kOther;
  }
}

const char* fields_of(Kind k) {
  switch (k) {
    case Kind::kNetto:
      return "threshold_m_s, off_m_s, confirm_s";
    case Kind::kEkf:
      return "trigger_m_s, mccready_m_s, confirm_s";
    case Kind::kOutput:
      return "rising_on, rising_off, model_id, confirm_s";
    default:
      return "confirm_s";
  }
}

}  // namespace

const config::MethodSettings* DetectorSettingsFile::find(detection::Method m) const {
  const auto it = methods.find(m);
  return it == methods.end() ? nullptr : &it->second;
}

std::string DetectorSettingsFile::method_names() const {
  std::string out;
  for (const auto& [m, s] : methods) out += (out.empty() ? "" : ", ") + s.method();
  return out;
}

DetectorSettingsFile parse_detector_settings(const std::string& text, const std::string& source) {
  config::DetectorSettings proto;
  if (const auto error = parse_text_format(text, proto)) throw InputError(fmt::format("{}:{}", source, *error));
  DetectorSettingsFile out;
  out.path = source;
  out.chosen_on = proto.chosen_on();
  if (proto.method_size() == 0) throw InputError(fmt::format("{}: method: missing; at least one method's settings", source));
  for (int i = 0; i < proto.method_size(); ++i) {
    const auto& s = proto.method(i);
    const std::string where = fmt::format("{}: method[{}]", source, i);
    if (!s.has_method()) throw InputError(fmt::format("{}.method: missing; the method's name", where));
    detection::Method m;
    try {
      m = detection::method_from_name(s.method());
    } catch (const InputError&) {
      throw InputError(fmt::format("{}.method: '{}' is unknown; allowed: {}", where, s.method(), detection::method_list()));
    }
    const Kind kind = kind_of(m);
    const auto given = [&](bool has, const char* field, Kind owner) {
      if (has && kind != owner)
        throw InputError(fmt::format("{}.{}: not a setting of {}; its settings: {}", where, field, s.method(), fields_of(kind)));
    };
    given(s.has_threshold_m_s(), "threshold_m_s", Kind::kNetto);
    given(s.has_off_m_s(), "off_m_s", Kind::kNetto);
    given(s.has_trigger_m_s(), "trigger_m_s", Kind::kEkf);
    given(s.has_mccready_m_s(), "mccready_m_s", Kind::kEkf);
    given(s.has_rising_on(), "rising_on", Kind::kOutput);
    given(s.has_rising_off(), "rising_off", Kind::kOutput);
    const auto range = [&](bool has, const char* field, double v, double lo, double hi, const char* unit) {
      if (has && !(v >= lo && v <= hi))
        throw InputError(fmt::format("{}.{}: {} is out of range; allowed {} ... {}{}", where, field, v, lo, hi, unit));
    };
    range(s.has_threshold_m_s(), "threshold_m_s", s.threshold_m_s(), -5.0, 10.0, " m/s");
    range(s.has_off_m_s(), "off_m_s", s.off_m_s(), -10.0, s.has_threshold_m_s() ? s.threshold_m_s() : 10.0,
          s.has_threshold_m_s() ? " m/s (at most its threshold_m_s)" : " m/s");
    range(s.has_trigger_m_s(), "trigger_m_s", s.trigger_m_s(), -5.0, 10.0, " m/s");
    range(s.has_mccready_m_s(), "mccready_m_s", s.mccready_m_s(), -5.0, 5.0, " m/s");
    range(s.has_rising_on(), "rising_on", s.rising_on(), -1.0, 1.0, "");
    range(s.has_rising_off(), "rising_off", s.rising_off(), -1.0, s.has_rising_on() ? s.rising_on() : 1.0,
          s.has_rising_on() ? " (at most its rising_on)" : "");
    range(s.has_confirm_s(), "confirm_s", s.confirm_s(), 0.0, 600.0, " s");
    if (s.has_model_id() && kind != Kind::kOutput)
      throw InputError(fmt::format("{}.model_id: not a setting of {}; its settings: {}", where, s.method(), fields_of(kind)));
    if (!out.methods.emplace(m, s).second)
      throw InputError(fmt::format("{}.method: '{}' is given twice", where, s.method()));
    out.entry[m] = i;
  }
  return out;
}

DetectorSettingsFile load_detector_settings(const std::string& path) {
  return parse_detector_settings(read_text_file(path, "detector settings"), path);
}

bool apply_settings(const DetectorSettingsFile& file, detection::DetectorOptions& o) {
  const auto* found = file.find(o.method);
  if (!found) return false;
  const auto& s = *found;
  const std::string where = fmt::format("{}: method[{}] ({})", file.path, file.entry.at(o.method), s.method());
  if (s.has_confirm_s()) o.confirm_s = s.confirm_s();
  switch (kind_of(o.method)) {
    case Kind::kNetto:
      if (s.has_threshold_m_s()) o.netto.threshold_m_s = o.locator.netto.threshold_m_s = s.threshold_m_s();
      if (s.has_off_m_s()) o.netto.off_m_s = o.locator.netto.off_m_s = s.off_m_s();
      if (o.netto.off_m_s > o.netto.threshold_m_s)  // NaN: the threshold
        throw InputError(fmt::format("{}: off_m_s {} is above the threshold_m_s {}; it must be at most it", where,
                                     o.netto.off_m_s, o.netto.threshold_m_s));
      break;
    case Kind::kEkf:
      if (s.has_trigger_m_s()) o.ekf.trigger_m_s = s.trigger_m_s();
      if (s.has_mccready_m_s()) o.ekf.mccready_m_s = s.mccready_m_s();
      break;
    case Kind::kOutput: {
      if (!s.has_rising_on() && !s.has_rising_off() && !s.has_model_id()) break;
      if (!o.model || !o.model->detector) throw InputError(fmt::format("{}: its model is needed first", where));
      if (s.has_model_id() && s.model_id() != o.model->model_id)
        throw InputError(fmt::format("{}: chosen for model {}, not this one ({}): give that model, or settings chosen for this one",
                                     where, s.model_id(), o.model->model_id));
      auto& d = *o.model->detector;
      if (s.has_rising_on()) d.rising_on = s.rising_on();
      if (s.has_rising_off()) d.rising_off = s.rising_off();
      if (!(d.rising_off <= d.rising_on))
        throw InputError(fmt::format("{}: rising_off {} is above the rising_on {}; it must be at most it", where, d.rising_off,
                                     d.rising_on));
      break;
    }
    case Kind::kOther:
      break;
  }
  return true;
}

config::MethodSettings settings_of(const detection::DetectorOptions& o, const std::string& setting) {
  config::MethodSettings s;
  s.set_method(detection::method_name(o.method));
  s.set_confirm_s(o.confirm_s);
  s.set_setting(setting);
  switch (kind_of(o.method)) {
    case Kind::kNetto: {
      const auto& n = o.method == detection::Method::kLocator ? o.locator.netto : o.netto;
      s.set_threshold_m_s(n.threshold_m_s);
      if (std::isfinite(n.off_m_s)) s.set_off_m_s(n.off_m_s);
      break;
    }
    case Kind::kEkf:
      s.set_trigger_m_s(o.ekf.trigger_m_s);
      s.set_mccready_m_s(o.ekf.mccready_m_s);
      break;
    case Kind::kOutput:
      if (o.model && o.model->detector) {
        s.set_rising_on(o.model->detector->rising_on);
        s.set_rising_off(o.model->detector->rising_off);
        s.set_model_id(o.model->model_id);
      }
      break;
    case Kind::kOther:
      break;
  }
  return s;
}

void write_detector_settings(const std::string& path, const config::DetectorSettings& settings) {
  std::string text;
  google::protobuf::TextFormat::Printer printer;
  printer.SetUseShortRepeatedPrimitives(true);
  printer.PrintToString(settings, &text);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << "# Each method's decision settings, as a search chose them (schema DetectorSettings in\n"
         "# idl/experiment.proto). Run them with `updraft flight --settings FILE` or\n"
         "# `updraft-detector --settings FILE`.\n"
      << text;
  out.flush();
  if (!out) throw InputError(fmt::format("{}: cannot write the detector settings", path));
}

}  // namespace updraft::experiment
