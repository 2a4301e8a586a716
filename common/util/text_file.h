#pragma once
/// Reading a whole input file as text, with the error every reader gives when it cannot.

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <string>

#include "util/error.h"

namespace updraft {

/// The bytes of `path`; throws InputError "<path>: cannot open <what>".
inline std::string read_text_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open {}", path, what));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace updraft
