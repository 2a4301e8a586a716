#include "util/subprocess.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <utility>

extern char** environ;

namespace updraft {

namespace {

std::vector<std::string> merged_environment(const std::map<std::string, std::string>& extra) {
  std::map<std::string, std::string> merged;
  for (char** e = environ; *e; ++e) {
    const std::string kv(*e);
    const auto eq = kv.find('=');
    if (eq != std::string::npos) merged[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  for (const auto& [k, v] : extra) merged[k] = v;
  std::vector<std::string> out;
  for (const auto& [k, v] : merged) out.push_back(k + "=" + v);
  return out;
}

}  // namespace

Subprocess::Subprocess(std::vector<std::string> argv, SpawnOptions options) : group_(options.own_process_group) {
  using Output = SpawnOptions::Output;
  // Every descriptor made here, closed on any way out until the child has its copies.
  int out_pipe[2] = {-1, -1};
  int err_pipe[2] = {-1, -1};
  int report_pipe[2] = {-1, -1};
  auto close_all = [&] {
    for (int* p : {out_pipe, err_pipe, report_pipe})
      for (int i : {0, 1})
        if (p[i] >= 0) close(std::exchange(p[i], -1));
  };
  auto fail = [&](const std::string& what) {
    const int error = errno;
    close_all();
    throw std::runtime_error(what + ": " + std::strerror(error));
  };
  if (options.output == Output::kCapture && (pipe2(out_pipe, O_CLOEXEC) != 0 || pipe2(err_pipe, O_CLOEXEC) != 0)) fail("pipe");
  if (options.report_fd >= 0) {
    if (options.report_fd <= STDERR_FILENO) {
      errno = EINVAL;
      fail("report descriptor " + std::to_string(options.report_fd));
    }
    if (pipe2(report_pipe, O_CLOEXEC) != 0) fail("pipe");
    // The child's end above every descriptor the child is given: on report_fd itself a dup2
    // would leave close-on-exec set, and on 0 ... 2 (closed in this process) the output's
    // redirection would overwrite it.
    if (report_pipe[1] <= options.report_fd) {
      const int moved = fcntl(report_pipe[1], F_DUPFD_CLOEXEC, options.report_fd + 1);
      if (moved < 0) fail("fcntl");
      close(std::exchange(report_pipe[1], moved));
    }
    // Both ends non-blocking: we never wait on it, and the child's writes fail rather than
    // block when we lag (the flag belongs to the pipe, not to a descriptor of the child's).
    if (fcntl(report_pipe[0], F_SETFL, O_NONBLOCK) != 0 || fcntl(report_pipe[1], F_SETFL, O_NONBLOCK) != 0) fail("fcntl");
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (options.output == Output::kCapture) {
    posix_spawn_file_actions_adddup2(&actions, out_pipe[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
  } else if (options.output == Output::kLogFile) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, options.log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  if (options.report_fd >= 0) posix_spawn_file_actions_adddup2(&actions, report_pipe[1], options.report_fd);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGPIPE);  // ignored here, say by a farm writing to its progress pipe
  posix_spawnattr_setsigdefault(&attr, &defaults);
  short flags = POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF;
  if (group_) {
    flags |= POSIX_SPAWN_SETPGROUP;
    posix_spawnattr_setpgroup(&attr, 0);
  }
  posix_spawnattr_setflags(&attr, flags);

  auto env_strings = merged_environment(options.env);
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, args[0], &actions, &attr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  out_fd_ = std::exchange(out_pipe[0], -1);
  err_fd_ = std::exchange(err_pipe[0], -1);
  report_fd_ = std::exchange(report_pipe[0], -1);
  close_all();  // the child's ends
  if (rc != 0) {
    for (int fd : {out_fd_, err_fd_, report_fd_})
      if (fd >= 0) close(fd);
    out_fd_ = err_fd_ = report_fd_ = -1;
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  }
  pid_ = pid;
  if (out_fd_ >= 0) {
    if (pipe2(wake_, O_CLOEXEC) != 0) {
      // Nothing may read the pipes: the child cannot go on for long, so it is not kept.
      const int error = errno;
      kill(group_ ? -pid_ : pid_, SIGKILL);
      while (waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
      }
      for (int fd : {out_fd_, err_fd_, report_fd_})
        if (fd >= 0) close(fd);
      pid_ = -1;
      throw std::runtime_error(std::string("pipe: ") + std::strerror(error));
    }
    drained_ = false;
    try {
      drainer_ = std::thread([this] { drain(); });
    } catch (const std::system_error& e) {  // no thread: as above, the child is not kept
      kill(group_ ? -pid_ : pid_, SIGKILL);
      while (waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
      }
      for (int fd : {out_fd_, err_fd_, report_fd_, wake_[0], wake_[1]})
        if (fd >= 0) close(fd);
      pid_ = -1;
      throw std::runtime_error(std::string("thread: ") + e.what());
    }
  }
}

void Subprocess::drain() {
  char buf[16384];
  int fds_open = 2;
  while (fds_open > 0) {
    pollfd fds[3] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}, {wake_[0], POLLIN, 0}};  // a negative fd is ignored
    if (poll(fds, 3, -1) < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (fds[2].revents != 0) break;  // told to stop
    for (int i = 0; i < 2; ++i) {
      if (!(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      int& fd = i == 0 ? out_fd_ : err_fd_;
      const ssize_t n = read(fd, buf, sizeof buf);
      if (n > 0) {
        std::lock_guard lock(mu_);
        (i == 0 ? out_ : err_).append(buf, static_cast<std::size_t>(n));
      } else if (n == 0 || (errno != EINTR && errno != EAGAIN)) {
        // At its end (the child closed it, or ended): poll would report it ready for ever.
        close(fd);
        fd = -1;
        --fds_open;
      }
    }
    grown_.notify_all();
  }
  {
    std::lock_guard lock(mu_);
    drained_ = true;
  }
  grown_.notify_all();
}

void Subprocess::stop_drain() {
  if (!drainer_.joinable()) return;
  const char byte = 1;
  while (write(wake_[1], &byte, 1) < 0 && errno == EINTR) {
  }
  drainer_.join();
  for (int& fd : wake_) {
    close(fd);
    fd = -1;
  }
}

void Subprocess::settle(std::unique_lock<std::mutex>& lock, std::chrono::milliseconds grace) {
  grown_.wait_for(lock, grace, [this] { return drained_; });
}

Subprocess::~Subprocess() {
  if (pid_ > 0) {
    // A child with its own group is reaped last: until then its pid is taken (a zombie holds
    // it), so the group it names is still ours and not some later process's.
    if (!exited_) kill(group_ ? -pid_ : pid_, SIGKILL);
    // What is left in its group, while its zombie still holds the group id (not after it was
    // reaped elsewhere: the id may be another's by now).
    if (group_ && !reaped_) kill(-pid_, SIGKILL);
    if (!reaped_) {
      int status = 0;
      while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
    }
  }
  stop_drain();  // a grandchild may still hold the pipes open: the thread is told to stop
  for (int fd : {out_fd_, err_fd_, report_fd_})
    if (fd >= 0) close(fd);
}

void Subprocess::signal(int sig) const {
  if (pid_ > 0 && !exited_) kill(group_ ? -pid_ : pid_, sig);
}

bool Subprocess::running() {
  if (exited_) return false;
  // The leader of its own group is not reaped here (see the destructor): WNOWAIT reads its
  // status and leaves the zombie.
  siginfo_t info{};
  const int flags = WEXITED | WNOHANG | (group_ ? WNOWAIT : 0);
  int rc = 0;
  while ((rc = waitid(P_PID, static_cast<id_t>(pid_), &info, flags)) < 0 && errno == EINTR) {
  }
  if (rc < 0) {
    // ECHILD: not ours to wait for any more (reaped elsewhere). It is not running, and its
    // exit status is lost.
    exited_ = true;
    reaped_ = true;
    exit_code_ = -1;
    return false;
  }
  if (info.si_pid != pid_) return true;  // still running
  exited_ = true;
  reaped_ = !group_;
  exit_code_ = info.si_code == CLD_EXITED ? info.si_status : 128 + info.si_status;
  return false;
}

int Subprocess::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::chrono::steady_clock::now() > deadline) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::unique_lock lock(mu_);
  settle(lock, std::chrono::milliseconds(500));
  return exit_code_;
}

int Subprocess::stop(std::chrono::milliseconds grace) {
  if (!running()) return exit_code_;
  signal(SIGTERM);
  signal(SIGCONT);  // a stopped child (SIGSTOP, a test's pause) handles its SIGTERM only once it runs
  if (wait(grace) >= 0) return exit_code_;
  signal(SIGKILL);
  return wait(std::chrono::seconds(10));
}

bool Subprocess::wait_for(const std::string& text, const std::function<bool(const std::string&)>& predicate,
                          std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  // The predicate sees a copy, outside the lock (the reader thread goes on meanwhile), taken
  // when the text has grown, at most every 10 ms: a chatty child costs a copy per slice.
  std::string seen;
  bool first = true;
  for (;;) {
    bool ended = false;
    {
      std::unique_lock lock(mu_);
      if (!first) {
        grown_.wait_until(lock, std::min(deadline, std::chrono::steady_clock::now() + std::chrono::milliseconds(20)),
                          [&] { return text.size() != seen.size() || drained_; });
      }
      if (first || text.size() != seen.size()) seen = text;  // output only grows
      ended = drained_;
    }
    const auto evaluated = std::chrono::steady_clock::now();
    if (predicate(seen)) return true;
    if (evaluated > deadline) return false;
    if (ended || !running()) {  // no more will come, or soon none: decide on all of it
      std::unique_lock lock(mu_);
      settle(lock, std::chrono::milliseconds(500));
      seen = text;
      lock.unlock();
      return predicate(seen);
    }
    first = false;
    std::this_thread::sleep_until(evaluated + std::chrono::milliseconds(10));
  }
}

bool Subprocess::wait_for_stderr(const std::function<bool(const std::string&)>& predicate,
                                 std::chrono::milliseconds timeout) {
  return wait_for(err_, predicate, timeout);
}

bool Subprocess::wait_for_stdout(const std::function<bool(const std::string&)>& predicate,
                                 std::chrono::milliseconds timeout) {
  return wait_for(out_, predicate, timeout);
}

std::string Subprocess::stderr_text() const {
  std::lock_guard lock(mu_);
  return err_;
}

std::string Subprocess::stdout_text() const {
  std::lock_guard lock(mu_);
  return out_;
}

bool Subprocess::read_report(std::string& into) {
  if (report_fd_ < 0) return false;
  char buf[16384];
  for (;;) {
    const ssize_t n = read(report_fd_, buf, sizeof buf);
    if (n > 0) {
      into.append(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && errno == EAGAIN) return true;
    close(report_fd_);  // at its end (0), or broken
    report_fd_ = -1;
    return false;
  }
}

bool Subprocess::wait_for_report(std::string& into, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const std::size_t before = into.size();
  while (report_fd_ >= 0) {
    const bool open = read_report(into);
    if (into.size() > before) return true;
    if (!open || std::chrono::steady_clock::now() > deadline) return false;
    pollfd fd{report_fd_, POLLIN, 0};
    poll(&fd, 1, 20);
  }
  return false;
}

int run_command(const std::vector<std::string>& argv, std::string* out, std::string* err,
                std::chrono::milliseconds timeout, std::map<std::string, std::string> env) {
  SpawnOptions o;
  o.output = SpawnOptions::Output::kCapture;
  o.env = std::move(env);
  o.own_process_group = true;
  Subprocess p(argv, o);
  const int rc = p.wait(timeout);
  if (out) *out = p.stdout_text();
  if (err) *err = p.stderr_text();
  return rc;
}

double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return s(u.ru_utime) + s(u.ru_stime);
}

std::string host_name() {
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  return host;
}

std::string executable_dir() { return std::filesystem::read_symlink("/proc/self/exe").parent_path().string(); }

std::string find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::istringstream dirs(path);
  for (std::string dir; std::getline(dirs, dir, ':');) {
    const auto candidate = std::filesystem::path(dir) / name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return {};
}

}  // namespace updraft
