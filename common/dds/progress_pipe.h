#pragma once
/// The farm's progress to the process that started it, through a pipe: `updraft run` reads
/// its farm's progress this way and not over DDS, so that supervising a sweep adds no
/// participant. (Under DDS-Security a participant of its own would be one more handshake
/// with every process, and Fast DDS 2.9.1 leaves some handshakes hanging: the fewer pairs,
/// the fewer stalls.) Other tools read the same samples on the sweep_progress topic.
///
/// A frame is a 4-byte little-endian length, then the sample as CDR (encode_cdr). A frame
/// is written in one write(2) of at most PIPE_BUF bytes, so it arrives whole or not at all.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "sweep.h"

namespace updraft::dds {

/// The farm's end. Never blocks: when the pipe is full (its reader lags or is stopped) the
/// sample is dropped, since the next one supersedes it; once the reader is gone it stops
/// writing. SIGPIPE is ignored in this process from construction on.
class ProgressPipeWriter {
 public:
  /// `fd` < 0: a writer that writes nothing. The descriptor is not owned; it must be a pipe
  /// (std::runtime_error otherwise), made non-blocking and close-on-exec here.
  explicit ProgressPipeWriter(int fd);
  /// False when the sample was not written (full pipe, reader gone, or none). The farm's
  /// folder and instance are left out: the reader has no use for them, and the frame stays
  /// within PIPE_BUF.
  bool write(const sweep::SweepProgress& progress);
  bool open() const { return fd_ >= 0; }

 private:
  int fd_;
  bool warned_long_ = false;
};

/// The reading end's decoder: bytes in as they come, the newest whole sample out.
class ProgressPipeReader {
 public:
  /// Appends bytes read from the pipe; decodes every whole frame. After a malformed frame
  /// (too long, or not a sample) it reads nothing more: failed() says why.
  void feed(std::string_view bytes);
  /// The newest sample decoded since the last call, if any.
  std::optional<sweep::SweepProgress> take();
  /// Why the stream was given up, or "".
  const std::string& failed() const { return failed_; }
  /// Forgets a partial frame and any failure (a new pipe: the farm was started again).
  void reset();

  static constexpr std::size_t kMaxFrameBytes = 4096;

 private:
  std::string buffer_;
  std::optional<sweep::SweepProgress> latest_;
  std::string failed_;
};

}  // namespace updraft::dds
