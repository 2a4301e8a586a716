#include "util/wedge_guard.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace updraft::util {

WedgeGuard::WedgeGuard(std::chrono::milliseconds bound, std::function<void()> on_wedged)
    : thread_([this, bound, on_wedged = std::move(on_wedged)] {
        std::unique_lock lock(mutex_);
        if (cv_.wait_for(lock, bound, [this] { return disarmed_; })) return;
        lock.unlock();
        on_wedged();
      }) {}

WedgeGuard::~WedgeGuard() {
  disarm();
  thread_.join();
}

void WedgeGuard::disarm() {
  {
    std::lock_guard lock(mutex_);
    disarmed_ = true;
  }
  cv_.notify_all();
}

void restart_self(const std::vector<int>& keep) {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  const std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> args;
  for (std::size_t at = 0; at < cmdline.size();) {
    const std::size_t end = cmdline.find('\0', at);
    args.push_back(cmdline.substr(at, end == std::string::npos ? std::string::npos : end - at));
    if (end == std::string::npos) break;
    at = end + 1;
  }
  if (args.empty()) return;
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  if (DIR* dir = opendir("/proc/self/fd")) {
    const int own = dirfd(dir);
    while (const dirent* e = readdir(dir)) {
      const int fd = std::atoi(e->d_name);
      if (fd > 2 && fd != own) fcntl(fd, F_SETFD, std::find(keep.begin(), keep.end(), fd) == keep.end() ? FD_CLOEXEC : 0);
    }
    closedir(dir);
  }
  // The signal mask outlives exec: the new image starts with none blocked, as a fresh one.
  sigset_t none;
  sigemptyset(&none);
  pthread_sigmask(SIG_SETMASK, &none, nullptr);
  execv("/proc/self/exe", argv.data());
}

}  // namespace updraft::util
