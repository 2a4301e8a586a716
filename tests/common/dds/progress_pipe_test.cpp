// The farm's progress to `updraft run` through a pipe: what arrives, what a lagging or gone
// reader does to the farm, and what garbage does to the reader.
#include "dds/progress_pipe.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <string>

#include "dds/catalogue.h"
#include "util/subprocess.h"

namespace {

using updraft::dds::ProgressPipeReader;
using updraft::dds::ProgressPipeWriter;
namespace sweep = updraft::sweep;
using namespace std::chrono_literals;

sweep::SweepProgress progress(std::uint32_t done) {
  sweep::SweepProgress p;
  p.sweep_id("s-0123456789abcdef");
  p.farm("0102030405060708090a0b0c");
  p.runs_done(done);
  p.runs_total(21000);
  p.workers_alive(2);
  p.waiting_for(done % 2 ? "glider" : "");
  p.output_dir(std::string(3000, 'o'));  // a long path: left out, so the frame fits
  return p;
}

std::string drain(int fd) {
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = read(fd, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
  return out;
}

struct Pipe {
  Pipe() { EXPECT_EQ(pipe2(fds, O_CLOEXEC), 0); }
  ~Pipe() {
    for (int fd : fds)
      if (fd >= 0) close(fd);
  }
  void close_reader() { close(std::exchange(fds[0], -1)); }
  int fds[2] = {-1, -1};
};

TEST(ProgressPipe, SamplesCrossWholeAndTheReaderKeepsTheNewest) {
  // GIVEN a pipe with the farm's writer on one end
  Pipe pipe;
  ProgressPipeWriter writer(pipe.fds[1]);
  // WHEN three samples are written and read back a byte at a time
  for (std::uint32_t done : {10u, 11u, 12u}) ASSERT_TRUE(writer.write(progress(done)));
  ASSERT_EQ(fcntl(pipe.fds[0], F_SETFL, O_NONBLOCK), 0);
  const std::string bytes = drain(pipe.fds[0]);
  ProgressPipeReader reader;
  std::uint32_t seen = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    reader.feed(std::string_view(bytes).substr(i, 1));
    if (auto p = reader.take()) {
      // THEN each sample appears once its last byte is in, with what the reader needs ...
      EXPECT_EQ(p->runs_done(), 10u + seen);
      EXPECT_EQ(p->runs_total(), 21000u);
      EXPECT_EQ(p->waiting_for(), seen % 2 ? "glider" : "");  // odd counts wait for the glider
      EXPECT_EQ(p->sweep_id(), "s-0123456789abcdef");
      // ... and without what it does not (the farm's folder, which could outgrow a frame)
      EXPECT_EQ(p->output_dir(), "");
      ++seen;
    }
  }
  EXPECT_EQ(seen, 3u);
  EXPECT_EQ(reader.failed(), "");
  // AND fed all at once, the reader hands over only the newest
  reader.feed(bytes);
  auto newest = reader.take();
  ASSERT_TRUE(newest);
  EXPECT_EQ(newest->runs_done(), 12u);
  EXPECT_FALSE(reader.take());
}

TEST(ProgressPipe, AFullPipeDropsSamplesAndAReaderThatIsGoneEndsTheWritingWithoutASignal) {
  // GIVEN a reader that reads nothing (stopped, say)
  Pipe pipe;
  ProgressPipeWriter writer(pipe.fds[1]);
  // WHEN the farm writes on: THEN the writes fail at once once the pipe is full, never block
  int written = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (writer.write(progress(static_cast<std::uint32_t>(written)))) ++written;
  EXPECT_GT(written, 100);  // a 64 KiB pipe takes hundreds of frames first
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
  EXPECT_FALSE(writer.write(progress(0)));
  EXPECT_TRUE(writer.open());
  // AND what was written still reads back whole, in order
  ASSERT_EQ(fcntl(pipe.fds[0], F_SETFL, O_NONBLOCK), 0);
  ProgressPipeReader reader;
  reader.feed(drain(pipe.fds[0]));
  auto last = reader.take();
  ASSERT_TRUE(last);
  EXPECT_EQ(last->runs_done(), static_cast<std::uint32_t>(written - 1));
  // WHEN the reader goes away: THEN this process is not killed (SIGPIPE) and the writer stops
  pipe.close_reader();
  EXPECT_FALSE(writer.write(progress(1)));
  EXPECT_FALSE(writer.open());
  EXPECT_FALSE(writer.write(progress(2)));
}

TEST(ProgressPipe, ARefusedFrameEndsTheStreamWithAReasonAndAResetReadsANewOne) {
  const std::string good = [] {
    Pipe pipe;
    ProgressPipeWriter writer(pipe.fds[1]);
    EXPECT_TRUE(writer.write(progress(7)));
    fcntl(pipe.fds[0], F_SETFL, O_NONBLOCK);
    return drain(pipe.fds[0]);
  }();
  {
    // GIVEN a frame that claims a megabyte
    ProgressPipeReader reader;
    reader.feed(std::string("\x00\x00\x10\x00", 4));
    EXPECT_EQ(reader.failed(), "a progress frame of 1048576 bytes (at most 4092)");
    // THEN nothing after it is read, until a reset (the farm's next pipe)
    reader.feed(good);
    EXPECT_FALSE(reader.take());
    reader.reset();
    reader.feed(good);
    auto p = reader.take();
    ASSERT_TRUE(p);
    EXPECT_EQ(p->runs_done(), 7u);
  }
  {
    // GIVEN a length so close to 2^32 that adding the prefix to it would wrap
    ProgressPipeReader reader;
    reader.feed(std::string("\xfd\xff\xff\xff", 4) + good);
    EXPECT_EQ(reader.failed(), "a progress frame of 4294967293 bytes (at most 4092)");
    EXPECT_FALSE(reader.take());
  }
  {
    // GIVEN a frame of the right size whose bytes are no sample (a string longer than the frame)
    ProgressPipeReader reader;
    std::string bad = good;
    bad[4 + 4 + 1] = '\xff';  // the sweep id's length (after the frame length and the CDR header): 65 kB
    reader.feed(bad);
    EXPECT_NE(reader.failed().find("that is no SweepProgress sample"), std::string::npos) << reader.failed();
    EXPECT_FALSE(reader.take());
  }
}

TEST(ProgressPipe, AChildWritesItsReportsOnTheDescriptorItWasGiven) {
  // GIVEN a child given the report pipe as the very descriptor the pipe's write end is made
  // on here (a dup2 onto itself would leave it closed in the child)
  int probe[2];
  ASSERT_EQ(pipe2(probe, O_CLOEXEC), 0);
  const int target = probe[1];
  close(probe[0]);
  close(probe[1]);
  updraft::SpawnOptions o;
  o.report_fd = target;  // (output inherited: captured, its pipes would take that number first)
  updraft::Subprocess child({"/bin/sh", "-c", "printf 'through %s' " + std::to_string(target) + " >&" + std::to_string(target)}, o);
  // WHEN it has written and ended
  EXPECT_EQ(child.wait(30s), 0);
  // THEN what it wrote is read without waiting, up to the pipe's end
  std::string got;
  EXPECT_FALSE(child.read_report(got));
  EXPECT_EQ(got, "through " + std::to_string(target));
  EXPECT_FALSE(child.read_report(got));
  EXPECT_EQ(got, "through " + std::to_string(target));
  // AND a descriptor the child cannot be given is an error that names it
  updraft::SpawnOptions bad;
  bad.report_fd = 2;
  EXPECT_THROW(updraft::Subprocess({"/bin/true"}, bad), std::runtime_error);
}

TEST(ProgressPipe, AWriterGivenSomethingElseThanAPipeRefusesIt) {
  // (its flags would be changed for whoever else holds it: a terminal, a log file)
  const int fd = open("/dev/null", O_WRONLY | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  EXPECT_THROW(ProgressPipeWriter{fd}, std::runtime_error);
  EXPECT_EQ(fcntl(fd, F_GETFL) & O_NONBLOCK, 0);
  close(fd);
}

}  // namespace
