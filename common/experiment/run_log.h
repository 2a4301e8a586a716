#pragma once
/// Append-only log of finished runs, so that a restarted coordinator resumes where the
/// previous one stopped. Records reach the kernel at each flush() (the farm flushes after
/// every results sample): a killed process loses at most what it had not flushed, which is
/// recomputed; a record torn by a crash mid-write is cut off on reopen.

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "experiment/config.h"

namespace updraft::experiment {

class RunLog {
 public:
  /// Opens (or creates) the log in `dir` for the sweep `sweep_id`; calls `on_record` for
  /// every run already logged. Throws InputError if `dir` holds another sweep's log.
  RunLog(const std::string& dir, const ExperimentSpec& spec, const std::string& sweep_id,
         const std::function<void(std::size_t alpha_index, std::uint32_t run_index, std::vector<double> outputs)>& on_record);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  void append(std::size_t alpha_index, std::uint32_t run_index, const std::vector<double>& outputs);
  /// Hands what was appended to the kernel; throws on failure.
  void flush();
  const std::string& dir() const { return dir_; }
  /// Closes and deletes the log (after the output folder is complete).
  void remove();

 private:
  std::string dir_;
  std::string path_;
  std::FILE* file_ = nullptr;
  std::string buffer_;  ///< a record's bytes, reused
};

}  // namespace updraft::experiment
