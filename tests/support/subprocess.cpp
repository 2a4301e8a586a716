#include "support/subprocess.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace updraft::test {

Subprocess::Subprocess(std::vector<std::string> argv, std::map<std::string, std::string> env) {
  int out_pipe[2];
  int err_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0 || pipe2(err_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  // Own process group, so that signal() and the destructor reach the child's children too.
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);

  std::map<std::string, std::string> merged;
  for (char** e = environ; *e; ++e) {
    std::string kv(*e);
    const auto eq = kv.find('=');
    if (eq != std::string::npos) merged[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  for (auto& [k, v] : env) merged[k] = v;
  std::vector<std::string> env_strings;
  for (auto& [k, v] : merged) env_strings.push_back(k + "=" + v);
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);

  const int rc = posix_spawn(&pid_, args[0], &actions, &attr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  close(out_pipe[1]);
  close(err_pipe[1]);
  out_fd_ = out_pipe[0];
  err_fd_ = err_pipe[0];
  if (rc != 0) {
    close(out_fd_);
    close(err_fd_);
    throw std::runtime_error("posix_spawn failed for " + argv[0]);
  }
}

Subprocess::~Subprocess() {
  if (!exited_ && pid_ > 0) {
    kill(-pid_, SIGKILL);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
  if (pid_ > 0) kill(-pid_, SIGKILL);  // grandchildren left in the group
  if (out_fd_ >= 0) close(out_fd_);
  if (err_fd_ >= 0) close(err_fd_);
}

void Subprocess::signal(int sig) const {
  if (pid_ > 0 && !exited_) kill(-pid_, sig);
}

void Subprocess::pump(int timeout_ms) {
  // Drain whatever is there (up to 1 MiB a call), waiting at most `timeout_ms` for the first byte.
  char buf[16384];
  for (int round = 0; round < 64; ++round) {
    pollfd fds[2] = {{out_fd_, POLLIN, 0}, {err_fd_, POLLIN, 0}};
    if (poll(fds, 2, round == 0 ? timeout_ms : 0) <= 0) return;
    bool got = false;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].revents & (POLLIN | POLLHUP)) {
        const ssize_t n = read(fds[i].fd, buf, sizeof buf);
        if (n > 0) {
          (i == 0 ? out_ : err_).append(buf, static_cast<std::size_t>(n));
          got = true;
        }
      }
    }
    if (!got) return;
  }
}

bool Subprocess::running() {
  if (exited_) return false;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) {
    exited_ = true;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return false;
  }
  return true;
}

int Subprocess::wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (running()) {
    if (std::chrono::steady_clock::now() > deadline) return -1;
    pump(20);
  }
  // Drain what is left in the pipes.
  for (int i = 0; i < 50; ++i) {
    const auto before = out_.size() + err_.size();
    pump(0);
    if (out_.size() + err_.size() == before) break;
  }
  return exit_code_;
}

bool Subprocess::wait_for_stderr(const std::function<bool(const std::string&)>& predicate,
                                 std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!predicate(err_)) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    if (!running()) {
      pump(0);
      return predicate(err_);
    }
    pump(20);
  }
  return true;
}

bool Subprocess::wait_for_stdout(const std::function<bool(const std::string&)>& predicate,
                                 std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!predicate(out_)) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    if (!running()) {
      pump(0);
      return predicate(out_);
    }
    pump(20);
  }
  return true;
}

const std::string& Subprocess::stderr_text() {
  pump(0);
  return err_;
}

const std::string& Subprocess::stdout_text() {
  pump(0);
  return out_;
}

int run_command(const std::vector<std::string>& argv, std::string* out, std::string* err,
                std::chrono::milliseconds timeout, std::map<std::string, std::string> env) {
  Subprocess p(argv, std::move(env));
  const int rc = p.wait(timeout);
  if (out) *out = p.stdout_text();
  if (err) *err = p.stderr_text();
  return rc;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TempDir::TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "updraft-test-XXXXXX").string();
  if (!mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace updraft::test
