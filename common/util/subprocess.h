#pragma once
/// The one subprocess helper, for the launcher, the plotting step and the tests: a child
/// started with posix_spawn, its signals unblocked and SIGINT/SIGTERM/SIGPIPE at their
/// defaults (our services block the first two in every thread, and the farm ignores SIGPIPE:
/// a child would inherit that), its output either
/// appended to a log file, inherited, or captured through pipes. Captured output is read by a
/// thread of its own from the start, whatever the owner is doing: a child that logs more than
/// a pipe holds (64 KiB) while nobody waits on it never blocks in its writes. The object owns
/// the child: destroying it kills a child still running (its whole process group when it has
/// one), so nothing is left behind.

#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace updraft {

struct SpawnOptions {
  enum class Output { kInherit, kLogFile, kCapture };
  Output output = Output::kInherit;
  std::string log_file;                     ///< kLogFile: stdout and stderr appended here
  std::map<std::string, std::string> env;   ///< added to (or overriding) our environment
  bool own_process_group = false;           ///< signal() then reaches the child's children
  /// >= 3: the child gets the write end of a pipe as this descriptor, non-blocking, and
  /// read_report() reads what it writes there (a channel beside its output, for a child's
  /// reports to the one that started it).
  int report_fd = -1;
};

class Subprocess {
 public:
  /// argv[0] is a path. Throws std::runtime_error when the child cannot be started.
  explicit Subprocess(std::vector<std::string> argv, SpawnOptions options = {});
  ~Subprocess();
  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;

  int pid() const { return pid_; }
  /// Sends `sig` to the child (to its process group if it has its own).
  void signal(int sig) const;
  /// Reaps without blocking; false once it has ended (also when it was reaped elsewhere:
  /// then exit_code() is -1).
  bool running();
  /// The exit code once ended: the status, or 128 + signal.
  std::optional<int> exit_code() const { return exited_ ? std::optional<int>(exit_code_) : std::nullopt; }
  /// Waits for the end; the exit code, or -1 on timeout.
  int wait(std::chrono::milliseconds timeout);
  /// SIGTERM (and SIGCONT, so that a stopped child handles it; with its own group, the whole
  /// group is resumed), then SIGKILL after `grace`; returns the exit code.
  int stop(std::chrono::milliseconds grace);

  /// kCapture: waits until `predicate(all of the output so far)` holds, the child has ended
  /// (then the predicate decides on all it wrote) or the time is up. The predicate gets a
  /// copy, from this thread, whenever the output grew (at most every 10 ms).
  bool wait_for_stderr(const std::function<bool(const std::string&)>& predicate, std::chrono::milliseconds timeout);
  bool wait_for_stdout(const std::function<bool(const std::string&)>& predicate, std::chrono::milliseconds timeout);
  /// kCapture: all the child has written there so far (a copy: the reader thread goes on).
  std::string stderr_text() const;
  std::string stdout_text() const;
  /// report_fd: appends what the child wrote to its report pipe since the last call, without
  /// waiting; false once the pipe is at its end (the child closed it or ended) and empty.
  bool read_report(std::string& into);
  /// report_fd: waits up to `timeout` for bytes on the report pipe and appends them; false
  /// when none came (time up, or the pipe at its end).
  bool wait_for_report(std::string& into, std::chrono::milliseconds timeout);

 private:
  /// The reader thread: appends what comes on out_fd_ and err_fd_ (its own from the start)
  /// until both are at their end or wake_ is written.
  void drain();
  /// Waits (up to `grace`) until both pipes are at their end: what the child wrote before
  /// it ended is then all in out_ and err_. A grandchild may hold them open: hence the bound.
  void settle(std::unique_lock<std::mutex>& lock, std::chrono::milliseconds grace);
  bool wait_for(const std::string& text, const std::function<bool(const std::string&)>& predicate,
                std::chrono::milliseconds timeout);
  void stop_drain();
  int pid_ = -1;
  bool group_ = false;
  int out_fd_ = -1;      ///< the reader thread's, while it runs
  int err_fd_ = -1;      ///< the reader thread's, while it runs
  int wake_[2] = {-1, -1};  ///< written to stop the reader thread
  int report_fd_ = -1;   ///< our end of the report pipe
  bool exited_ = false;
  bool reaped_ = false;  ///< its zombie is gone (a group leader stays one until destroyed)
  int exit_code_ = -1;
  mutable std::mutex mu_;           ///< guards out_, err_, drained_
  std::condition_variable grown_;   ///< out_ or err_ grew, or drained_ became true
  std::string out_;
  std::string err_;
  bool drained_ = true;  ///< the reader thread is done (no capture: never started)
  std::thread drainer_;
};

/// Runs a command to completion (bounded by `timeout`, then killed), capturing its output;
/// returns the exit code, or -1 on timeout.
int run_command(const std::vector<std::string>& argv, std::string* out, std::string* err,
                std::chrono::milliseconds timeout = std::chrono::seconds(120),
                std::map<std::string, std::string> env = {});

/// CPU time (user + system) this process has used so far, in seconds.
double process_cpu_s();

/// This machine's host name (gethostname).
std::string host_name();

/// Directory of the running executable.
std::string executable_dir();

/// Full path of `name` found on PATH, or empty.
std::string find_on_path(const std::string& name);

}  // namespace updraft
