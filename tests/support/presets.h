#pragma once
/// The presets of deploy/experiments as the unit tests vary them: the quick preset with a few
/// fields overridden, as a study variant is made (experiment/study.h).

#include <google/protobuf/text_format.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "experiment/config.h"
#include "experiment/study.h"

namespace updraft::test {

inline const std::string kPresets = std::string(UPDRAFT_SOURCE_DIR) + "/deploy/experiments";

/// The quick preset with `extra` (text format) merged in, named `name` (default
/// "quick+<extra>").
inline experiment::ExperimentSpec quick_with(const std::string& extra, const std::string& name = "") {
  std::ifstream in(kPresets + "/quick.textproto");
  std::ostringstream s;
  s << in.rdbuf();
  config::Experiment e;
  if (const auto error = experiment::parse_text_format(s.str(), e)) throw std::runtime_error(*error);
  if (const auto error = experiment::apply_overrides(e, extra)) throw std::runtime_error(*error);
  std::string text;
  google::protobuf::TextFormat::PrintToString(e, &text);
  return experiment::parse_experiment(text, name.empty() ? "quick+" + extra : name, kPresets);
}

}  // namespace updraft::test
