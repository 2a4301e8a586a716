#include "experiment/run_log.h"

#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "state.pb.h"
#include "util/error.h"

namespace updraft::experiment {
namespace fs = std::filesystem;
namespace {

constexpr std::uint32_t kStateFormatVersion = 1;

bool read_record(std::FILE* f, std::string& bytes) {
  unsigned char len_bytes[4];
  if (std::fread(len_bytes, 1, 4, f) != 4) return false;
  const std::uint32_t len = len_bytes[0] | (len_bytes[1] << 8U) | (len_bytes[2] << 16U) | (static_cast<std::uint32_t>(len_bytes[3]) << 24U);
  if (len > (64U << 20U)) return false;
  bytes.resize(len);
  return std::fread(bytes.data(), 1, len, f) == len;
}

void write_record(std::FILE* f, const std::string& bytes) {
  const auto len = static_cast<std::uint32_t>(bytes.size());
  const unsigned char len_bytes[4] = {static_cast<unsigned char>(len), static_cast<unsigned char>(len >> 8U),
                                      static_cast<unsigned char>(len >> 16U), static_cast<unsigned char>(len >> 24U)};
  if (std::fwrite(len_bytes, 1, 4, f) != 4 || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) {
    throw std::runtime_error("run log: write failed");
  }
}

}  // namespace

RunLog::RunLog(const std::string& dir, const ExperimentSpec& spec, const std::string& sweep_id,
               const std::function<void(std::size_t, std::uint32_t, std::vector<double>)>& on_record)
    : dir_(dir), path_((fs::path(dir) / "runs.log").string()) {
  fs::create_directories(dir_);
  state::StateHeader expected;
  expected.set_format_version(kStateFormatVersion);
  expected.set_sweep_id(sweep_id);
  expected.set_alphas(static_cast<std::uint32_t>(spec.alpha_deg.size()));
  expected.set_runs(spec.runs());
  expected.set_grid_points(static_cast<std::uint32_t>(spec.w_eval_m_s.size()));
  long good_end = 0;
  if (std::FILE* in = std::fopen(path_.c_str(), "rb")) {
    std::string bytes;
    state::StateHeader header;
    if (read_record(in, bytes) && header.ParseFromString(bytes)) {
      if (header.sweep_id() != sweep_id || header.format_version() != kStateFormatVersion) {
        std::fclose(in);
        throw InputError(fmt::format("{}: holds the state of sweep {} (format {}), not of {}; remove it or choose another "
                                     "--out",
                                     path_, header.sweep_id(), header.format_version(), sweep_id));
      }
      good_end = std::ftell(in);
      state::RunRecord rec;
      while (read_record(in, bytes) && rec.ParseFromString(bytes)) {
        if (rec.alpha_index() < spec.alpha_deg.size() && rec.run_index() < spec.runs() &&
            static_cast<std::size_t>(rec.output_size()) == spec.w_eval_m_s.size()) {
          on_record(rec.alpha_index(), rec.run_index(), {rec.output().begin(), rec.output().end()});
        }
        good_end = std::ftell(in);
      }
    }
    std::fclose(in);
  }
  if (good_end == 0) {
    file_ = std::fopen(path_.c_str(), "wb");
    if (!file_) throw std::runtime_error(fmt::format("{}: cannot create", path_));
    write_record(file_, expected.SerializeAsString());
    flush();
  } else {
    // Cut a torn last record, then append.
    if (truncate(path_.c_str(), good_end) != 0) throw std::runtime_error(fmt::format("{}: cannot truncate", path_));
    file_ = std::fopen(path_.c_str(), "ab");
    if (!file_) throw std::runtime_error(fmt::format("{}: cannot open for append", path_));
  }
}

RunLog::~RunLog() {
  if (file_) std::fclose(file_);
}

void RunLog::append(std::size_t alpha_index, std::uint32_t run_index, const std::vector<double>& outputs) {
  // One record and one buffer for the log's life: no allocation per run.
  static thread_local state::RunRecord rec;
  rec.set_alpha_index(static_cast<std::uint32_t>(alpha_index));
  rec.set_run_index(run_index);
  rec.mutable_output()->Assign(outputs.begin(), outputs.end());
  rec.SerializeToString(&buffer_);
  write_record(file_, buffer_);
}

void RunLog::flush() {
  if (file_ && std::fflush(file_) != 0) throw std::runtime_error(fmt::format("{}: write failed", path_));
}

void RunLog::remove() {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  fs::remove_all(dir_);
}

}  // namespace updraft::experiment
