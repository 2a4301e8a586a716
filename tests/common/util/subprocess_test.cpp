// The one subprocess helper: what it does when the child, or the system, misbehaves.
#include "util/subprocess.h"

#include <dirent.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <set>
#include <stdexcept>

namespace {

using namespace std::chrono_literals;
using updraft::SpawnOptions;
using updraft::Subprocess;

SpawnOptions captured() {
  SpawnOptions o;
  o.output = SpawnOptions::Output::kCapture;
  return o;
}

std::set<int> open_fds() {
  std::set<int> fds;
  if (DIR* d = opendir("/proc/self/fd")) {
    const int own = dirfd(d);
    while (const dirent* e = readdir(d))
      if (e->d_name[0] != '.' && std::atoi(e->d_name) != own) fds.insert(std::atoi(e->d_name));
    closedir(d);
  }
  return fds;
}

}  // namespace

TEST(Subprocess, AChildReapedElsewhereIsNotRunning) {
  // GIVEN a child that has ended and that someone else reaped
  Subprocess p({"/bin/true"});
  int status = 0;
  ASSERT_EQ(waitpid(p.pid(), &status, 0), p.pid());
  // THEN it is not taken for running (waitpid fails with ECHILD), and its status is unknown
  EXPECT_FALSE(p.running());
  EXPECT_EQ(p.exit_code(), -1);
}

TEST(Subprocess, AWaitOnAChildThatClosedItsPipesDoesNotSpin) {
  // GIVEN a child that closes stdout and stderr, then lives on for a second
  Subprocess p({"/bin/sh", "-c", "exec >&- 2>&-; sleep 1"}, captured());
  const double cpu0 = updraft::process_cpu_s();
  // WHEN we wait for it
  EXPECT_EQ(p.wait(10s), 0);
  // THEN the wait slept on the child rather than polling two hung-up pipes for a second
  EXPECT_LT(updraft::process_cpu_s() - cpu0, 0.3);
}

TEST(Subprocess, OutputIsKeptWhenThePipesCloseBeforeTheEnd) {
  Subprocess p({"/bin/sh", "-c", "echo out; echo err >&2; exec >&- 2>&-; sleep 0.2"}, captured());
  EXPECT_EQ(p.wait(10s), 0);
  EXPECT_EQ(p.stdout_text(), "out\n");
  EXPECT_EQ(p.stderr_text(), "err\n");
}

TEST(Subprocess, APipeThatCannotBeMadeLeaksNoDescriptor) {
  // GIVEN room for exactly one more pipe (two descriptors), not for the second: the limit
  // at the third free descriptor number
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_NOFILE, &old), 0);
  const std::set<int> before = open_fds();
  int limit = 0;
  for (int free_seen = 0; free_seen < 3; ++limit)
    if (!before.count(limit) && ++free_seen == 3) break;
  rlimit tight = old;
  tight.rlim_cur = static_cast<rlim_t>(limit);
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &tight), 0);
  // WHEN a captured child is started
  bool threw = false;
  try {
    Subprocess p({"/bin/true"}, captured());
  } catch (const std::runtime_error&) {
    threw = true;
  }
  ASSERT_EQ(setrlimit(RLIMIT_NOFILE, &old), 0);
  // THEN it fails, and the first pipe's two descriptors are closed again
  EXPECT_TRUE(threw);
  EXPECT_EQ(open_fds(), before);
}

TEST(Subprocess, DestroyingItKillsTheChildsWholeGroup) {
  // GIVEN a child in its own group that started a grandchild
  SpawnOptions o = captured();
  o.own_process_group = true;
  pid_t grandchild = 0;
  {
    Subprocess p({"/bin/sh", "-c", "sleep 30 & echo $!; wait"}, o);
    ASSERT_TRUE(p.wait_for_stdout([](const std::string& s) { return s.find('\n') != std::string::npos; }, 10s));
    grandchild = std::stoi(p.stdout_text());
    ASSERT_EQ(kill(grandchild, 0), 0);
  }
  // THEN the grandchild is gone with it (reaped by init: poll until it is)
  bool gone = false;
  for (int i = 0; i < 100 && !gone; ++i) {
    gone = kill(grandchild, 0) != 0;
    if (!gone) usleep(20'000);
  }
  EXPECT_TRUE(gone);
}

TEST(Subprocess, AGroupLeaderThatEndedStillHasItsExitCode) {
  SpawnOptions o = captured();
  o.own_process_group = true;
  Subprocess p({"/bin/sh", "-c", "exit 7"}, o);
  EXPECT_EQ(p.wait(10s), 7);
  EXPECT_FALSE(p.running());
  EXPECT_EQ(p.exit_code(), 7);
  Subprocess killed({"/bin/sleep", "30"}, o);
  killed.signal(SIGKILL);
  EXPECT_EQ(killed.wait(10s), 128 + SIGKILL);
}

TEST(Subprocess, AChildNobodyWaitsOnNeverBlocksOnAFullPipe) {
  // GIVEN a captured child that logs 1 MB on stderr (sixteen pipes' worth), then leaves a
  // mark, while the test waits on another child only: the one that waits for the mark
  const std::string flag = ::testing::TempDir() + "subprocess-mark-" + std::to_string(getpid());
  std::remove(flag.c_str());
  Subprocess loud({"/bin/sh", "-c", "head -c 1000000 /dev/zero | tr '\\0' x >&2; : > " + flag}, captured());
  Subprocess waiter({"/bin/sh", "-c", "while [ ! -e " + flag + " ]; do sleep 0.02; done"});
  // THEN the loud child was read meanwhile: it got to its mark, and every byte is kept
  EXPECT_EQ(waiter.wait(30s), 0) << "the loud child blocked in a write nobody read";
  EXPECT_EQ(loud.wait(10s), 0);
  EXPECT_EQ(loud.stderr_text(), std::string(1000000, 'x'));
  std::remove(flag.c_str());
}

TEST(Subprocess, AStoppedChildIsStoppedByItsSigtermNotKilledAfterTheGrace) {
  // GIVEN a child that is stopped (SIGSTOP: a test that paused it and then failed)
  Subprocess p({"/bin/sleep", "60"});
  ASSERT_EQ(kill(p.pid(), SIGSTOP), 0);
  siginfo_t info{};
  ASSERT_EQ(waitid(P_PID, static_cast<id_t>(p.pid()), &info, WSTOPPED | WNOWAIT), 0);
  ASSERT_EQ(info.si_code, CLD_STOPPED);
  // WHEN it is stopped with a grace longer than any test waits
  // THEN its SIGTERM ends it (128 + 15), not the SIGKILL after the grace (128 + 9)
  EXPECT_EQ(p.stop(60s), 128 + SIGTERM);
}
