#pragma once
/// Test helpers: the project's one subprocess helper (util/subprocess.h) in the form the
/// integration tests use it (output captured, own process group, so killing reaches the
/// child's children), plus temporary folders and whole-file reads.

#include <chrono>
#include <map>
#include <string>
#include <vector>

#include "util/subprocess.h"

namespace updraft::test {

using updraft::run_command;

/// A child of the test: output captured through pipes, in its own process group.
class Subprocess : public updraft::Subprocess {
 public:
  /// `report_fd` >= 3: the child also gets a report pipe there (the farm's --progress-fd).
  explicit Subprocess(std::vector<std::string> argv, std::map<std::string, std::string> env = {}, int report_fd = -1)
      : updraft::Subprocess(std::move(argv), options(std::move(env), report_fd)) {}

 private:
  static SpawnOptions options(std::map<std::string, std::string> env, int report_fd) {
    SpawnOptions o;
    o.output = SpawnOptions::Output::kCapture;
    o.env = std::move(env);
    o.own_process_group = true;
    o.report_fd = report_fd;
    return o;
  }
};

/// The whole content of a file ("" when it cannot be read).
std::string read_file(const std::string& path);

/// A fresh temporary folder, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace updraft::test
