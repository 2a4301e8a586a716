#pragma once
/// Errors that carry a user-facing message naming what was wrong and where.

#include <stdexcept>
#include <string>

namespace updraft {

/// Bad input from a file, a command line or the wire: the message names the source
/// (file, line, field) and what is allowed. Callers print it as one line and exit non-zero.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace updraft
