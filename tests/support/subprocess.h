#pragma once
/// RAII child process for integration tests: started with posix_spawn, its stderr and
/// stdout captured through pipes, waited on with a deadline, killed (whole process group)
/// when the object goes out of scope so no test leaves a process behind.

#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace updraft::test {

class Subprocess {
 public:
  /// argv[0] is a path. `env` entries are added to (or override) the test's environment.
  explicit Subprocess(std::vector<std::string> argv, std::map<std::string, std::string> env = {});
  ~Subprocess();
  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;

  int pid() const { return pid_; }
  /// Sends `signal` to the child's process group.
  void signal(int signal) const;
  /// Waits for exit; returns the exit code (128 + signal when killed) or -1 on timeout.
  int wait(std::chrono::milliseconds timeout);
  bool running();
  /// Reads output until `predicate(all stderr so far)` holds or the deadline passes.
  bool wait_for_stderr(const std::function<bool(const std::string&)>& predicate, std::chrono::milliseconds timeout);
  bool wait_for_stdout(const std::function<bool(const std::string&)>& predicate, std::chrono::milliseconds timeout);
  const std::string& stderr_text();
  const std::string& stdout_text();

 private:
  void pump(int timeout_ms);
  int pid_ = -1;
  int out_fd_ = -1;
  int err_fd_ = -1;
  bool exited_ = false;
  int exit_code_ = -1;
  std::string out_;
  std::string err_;
};

/// Runs a command to completion (bounded by `timeout`); returns exit code, fills outputs.
int run_command(const std::vector<std::string>& argv, std::string* out, std::string* err,
                std::chrono::milliseconds timeout = std::chrono::seconds(120),
                std::map<std::string, std::string> env = {});

/// The whole content of a file ("" when it cannot be read).
std::string read_file(const std::string& path);

/// A fresh temporary folder, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace updraft::test
