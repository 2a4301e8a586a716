#pragma once
/// Append-only log of finished runs, so that a restarted coordinator resumes where the
/// previous one stopped. Each record is framed by its length and a CRC-32 of its bytes, and
/// reaches the disk at each flush() (fdatasync; the farm flushes after every results
/// sample): a killed process or host loses at most what it had not flushed, which is
/// recomputed. On reopen, a torn or corrupt record ends the log there: it and what follows
/// are cut off (and recomputed); a header that is there but corrupt, or another sweep's,
/// is an error naming the file, never a silent fresh start.

#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "experiment/config.h"

namespace updraft::experiment {

/// What a log is of: records outside it are refused on reopen.
struct RunLogShape {
  std::string sweep_id;
  std::uint32_t alphas = 0;
  std::uint32_t runs = 0;
  std::uint32_t grid_points = 0;
};
RunLogShape run_log_shape(const ExperimentSpec& spec, const std::string& sweep_id);

struct RunLogOptions {
  /// fdatasync at every flush(). Off only where durability does not matter (the
  /// coordination simulator, whose "disk" is a process that is never powered off).
  bool sync = true;
};

class RunLog {
 public:
  using OnRecord = std::function<void(std::size_t alpha_index, std::uint32_t run_index, std::vector<double> outputs)>;
  /// Opens (or creates) the log in `dir`; calls `on_record` for every run already logged.
  /// Throws InputError naming the file if it holds another sweep's log, one of another
  /// shape, one written by an older format, or a corrupt header.
  RunLog(const std::string& dir, const RunLogShape& shape, const OnRecord& on_record, RunLogOptions options = {});
  RunLog(const std::string& dir, const ExperimentSpec& spec, const std::string& sweep_id, const OnRecord& on_record,
         RunLogOptions options = {})
      : RunLog(dir, run_log_shape(spec, sweep_id), on_record, options) {}
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  void append(std::size_t alpha_index, std::uint32_t run_index, const std::vector<double>& outputs);
  /// Hands what was appended to the kernel and, with `sync`, to the disk; throws on failure.
  void flush();
  const std::string& dir() const { return dir_; }
  const std::string& path() const { return path_; }
  /// Bytes cut off the end on opening (a torn or corrupt tail), 0 for a clean log.
  std::uint64_t cut_bytes() const { return cut_bytes_; }
  /// Closes and deletes the log (after the output folder is complete).
  void remove();

 private:
  std::string dir_;
  std::string path_;
  RunLogOptions options_;
  std::FILE* file_ = nullptr;
  std::string buffer_;  ///< a record's bytes, reused
  std::vector<char> stdio_buffer_;  ///< file_'s (setvbuf), closed before it goes
  void buffer_file();
  std::uint64_t cut_bytes_ = 0;
};

}  // namespace updraft::experiment
