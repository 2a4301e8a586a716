#include "dds/progress_pipe.h"

#include <fmt/format.h>
#include <fcntl.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <limits.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "dds/catalogue.h"

namespace updraft::dds {

static_assert(ProgressPipeReader::kMaxFrameBytes <= PIPE_BUF, "a frame must be one atomic pipe write");

ProgressPipeWriter::ProgressPipeWriter(int fd) : fd_(fd) {
  if (fd_ < 0) return;
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISFIFO(st.st_mode))
    throw std::runtime_error(fmt::format("progress descriptor {}: not a pipe", fd_));
  ::signal(SIGPIPE, SIG_IGN);  // a reader that is gone is an EPIPE, not our end
  // Non-blocking (Subprocess makes its report pipes so already; a pipe is no terminal whose
  // flags outlive us), and close-on-exec: the farm's own children (its plotting step) have no
  // business with it.
  const int flags = ::fcntl(fd_, F_GETFL);
  if (flags < 0 || ((flags & O_NONBLOCK) == 0 && ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK) < 0) ||
      ::fcntl(fd_, F_SETFD, FD_CLOEXEC) < 0)
    throw std::runtime_error(fmt::format("progress descriptor {}: {}", fd_, std::strerror(errno)));
}

bool ProgressPipeWriter::write(const sweep::SweepProgress& progress) {
  if (fd_ < 0) return false;
  sweep::SweepProgress lean = progress;
  lean.output_dir("");
  lean.farm("");
  const std::string cdr = encode_cdr(lean);
  std::string frame(4, '\0');
  const auto n = static_cast<std::uint32_t>(cdr.size());
  for (int i = 0; i < 4; ++i) frame[static_cast<std::size_t>(i)] = static_cast<char>((n >> (8 * i)) & 0xFFu);
  frame += cdr;
  if (frame.size() > ProgressPipeReader::kMaxFrameBytes) {  // a sweep id of kilobytes
    if (!warned_long_) spdlog::warn("a progress sample of {} bytes does not fit a pipe frame: not sent", frame.size());
    warned_long_ = true;
    return false;
  }
  for (;;) {
    const ssize_t written = ::write(fd_, frame.data(), frame.size());
    if (written == static_cast<ssize_t>(frame.size())) return true;
    if (written < 0 && errno == EINTR) continue;
    if (written < 0 && errno == EAGAIN) return false;  // full: the next sample supersedes this one
    fd_ = -1;  // EPIPE (the reader is gone) or broken: write nothing more
    return false;
  }
}

void ProgressPipeReader::feed(std::string_view bytes) {
  if (!failed_.empty()) return;
  buffer_.append(bytes);
  std::size_t at = 0;
  while (buffer_.size() - at >= 4) {
    std::uint32_t n = 0;
    for (int i = 0; i < 4; ++i) n |= static_cast<std::uint32_t>(static_cast<unsigned char>(buffer_[at + static_cast<std::size_t>(i)])) << (8 * i);
    if (n > kMaxFrameBytes - 4) {  // (not n + 4: that wraps for a length near 2^32)
      failed_ = fmt::format("a progress frame of {} bytes (at most {})", n, kMaxFrameBytes - 4);
      buffer_.clear();
      return;
    }
    if (buffer_.size() - at < 4 + std::size_t{n}) break;
    sweep::SweepProgress p;
    if (!decode_cdr(buffer_.substr(at + 4, n), p)) {
      failed_ = fmt::format("a progress frame of {} bytes that is no SweepProgress sample", n);
      buffer_.clear();
      return;
    }
    latest_ = std::move(p);
    at += 4 + n;
  }
  buffer_.erase(0, at);
}

std::optional<sweep::SweepProgress> ProgressPipeReader::take() { return std::exchange(latest_, std::nullopt); }

void ProgressPipeReader::reset() {
  buffer_.clear();
  latest_.reset();
  failed_.clear();
}

}  // namespace updraft::dds
