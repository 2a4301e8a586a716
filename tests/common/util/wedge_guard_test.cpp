// A step that must not hang.
#include "util/wedge_guard.h"

#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include <atomic>
#include <chrono>
#include <thread>

using updraft::util::WedgeGuard;
using namespace std::chrono_literals;

TEST(WedgeGuard, FiresWhenTheStepIsStillRunningPastTheBound) {
  std::atomic<bool> fired{false};
  {
    WedgeGuard guard(50ms, [&] { fired.store(true); });
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (!fired.load() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(5ms);  // the "hung" step
  }
  EXPECT_TRUE(fired.load());
}

TEST(WedgeGuard, StaysQuietWhenTheStepEndsInTime) {
  std::atomic<bool> fired{false};
  {
    WedgeGuard guard(10s, [&] { fired.store(true); });
    guard.disarm();
  }  // joins at once: disarming wakes the guard
  {
    WedgeGuard guard(10s, [&] { fired.store(true); });
  }  // the destructor disarms too
  EXPECT_FALSE(fired.load());
}

TEST(RestartSelf, RunsThisProgramAgainInThisProcessWithNoDescriptorLeftButTheKeptOnesAndNoSignalBlocked) {
  if (const char* fd = std::getenv("UPDRAFT_RESTART_SELF_FD")) {
    // The program started again (this test, run anew by the same arguments): the child says
    // what it finds, in its exit code.
    sigset_t mask;
    pthread_sigmask(SIG_SETMASK, nullptr, &mask);
    const bool fd_closed = fcntl(std::atoi(fd), F_GETFD) == -1;
    const bool kept_open = fcntl(std::atoi(std::getenv("UPDRAFT_RESTART_SELF_KEPT")), F_GETFD) >= 0;
    _exit(fd_closed && kept_open && !sigismember(&mask, SIGTERM) ? 42 : 43);
  }
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const int fd = open("/dev/null", O_RDONLY);  // as a participant's socket would be
    const int kept = open("/dev/null", O_RDONLY | O_CLOEXEC);  // as the farm's progress pipe, close-on-exec
    setenv("UPDRAFT_RESTART_SELF_FD", std::to_string(fd).c_str(), 1);
    setenv("UPDRAFT_RESTART_SELF_KEPT", std::to_string(kept).c_str(), 1);
    sigset_t term;
    sigemptyset(&term);
    sigaddset(&term, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &term, nullptr);  // as StopSignal leaves its threads
    updraft::util::restart_self({kept});
    _exit(1);  // exec failed
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 42) << "1: exec failed; 43: a descriptor or a blocked signal survived it, or the kept one did not";
}
