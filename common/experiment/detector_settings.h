#pragma once
/// A settings file (Protobuf text format, schema DetectorSettings in idl/experiment.proto):
/// each method's decision settings as a search chose them (`updraft benchmark` writes one for
/// the validation flights and one for a real set's validation logs), so that `updraft flight
/// --settings FILE` and `updraft-detector --settings FILE` run the methods as they were
/// chosen. Loaded and checked once: a method named twice or unknown, a field of another
/// method's kind, or a value out of its range is refused with one line naming the file, the
/// entry and the field.

#include <map>
#include <string>

#include "detection/detectors.h"
#include "experiment.pb.h"

namespace updraft::experiment {

/// A checked settings file: its entries by method.
struct DetectorSettingsFile {
  std::string path;
  std::string chosen_on;
  std::map<detection::Method, config::MethodSettings> methods;
  std::map<detection::Method, int> entry;  ///< each method's index in the file, for messages
  /// The methods it has settings for ("netto, ekf, learned"), for messages.
  std::string method_names() const;
  /// The entry for `m`, or null.
  const config::MethodSettings* find(detection::Method m) const;
};

/// Reads and checks `path`. Throws InputError naming the file, the entry and the field.
DetectorSettingsFile load_detector_settings(const std::string& path);
/// The same from text; `source` names it in messages.
DetectorSettingsFile parse_detector_settings(const std::string& text, const std::string& source);

/// `o` with the file's settings for its method, if it has any (whether it had). The learned
/// method's go into its model (o.model, which it needs first, and which must be the entry's
/// model_id where it names one). Throws InputError naming the file and the entry when the
/// model is missing or another, or when the settings with `o`'s own leave "rising" ending
/// above where it starts.
bool apply_settings(const DetectorSettingsFile& file, detection::DetectorOptions& o);

/// What `o`'s settings are for its method, as an entry (`setting`: how it reads).
config::MethodSettings settings_of(const detection::DetectorOptions& o, const std::string& setting);

/// Writes the entries as a settings file (text format, with a header saying what it is).
void write_detector_settings(const std::string& path, const config::DetectorSettings& settings);

}  // namespace updraft::experiment
