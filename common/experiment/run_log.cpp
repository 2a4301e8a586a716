#include "experiment/run_log.h"

#include <fmt/format.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "experiment/run.h"
#include "state.pb.h"
#include "util/error.h"

namespace updraft::experiment {
namespace fs = std::filesystem;
namespace {

/// 2: records framed by length and CRC-32 (1 had the length alone).
constexpr std::uint32_t kStateFormatVersion = 2;
constexpr std::uint32_t kMaxRecordBytes = 64U << 20U;

std::uint32_t le32(const unsigned char* b) {
  return b[0] | (b[1] << 8U) | (b[2] << 16U) | (static_cast<std::uint32_t>(b[3]) << 24U);
}
void put_le32(unsigned char* b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
}
std::uint32_t crc_of(const std::string& bytes) {
  return static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

enum class Read { kOk, kEnd, kTorn, kCorrupt };

/// One framed record: kEnd at a clean end of file, kTorn where the file ends inside a
/// record, kCorrupt where its length is impossible or its CRC does not match.
Read read_record(std::FILE* f, std::string& bytes) {
  unsigned char frame[8];
  const std::size_t got = std::fread(frame, 1, 8, f);
  if (got == 0) return Read::kEnd;
  if (got < 8) return Read::kTorn;
  const std::uint32_t len = le32(frame), crc = le32(frame + 4);
  if (len > kMaxRecordBytes) return Read::kCorrupt;
  bytes.resize(len);
  if (std::fread(bytes.data(), 1, len, f) != len) return Read::kTorn;
  return crc_of(bytes) == crc ? Read::kOk : Read::kCorrupt;
}

void write_record(std::FILE* f, const std::string& bytes, const std::string& path) {
  unsigned char frame[8];
  put_le32(frame, static_cast<std::uint32_t>(bytes.size()));
  put_le32(frame + 4, crc_of(bytes));
  if (std::fwrite(frame, 1, 8, f) != 8 || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) {
    throw std::runtime_error(fmt::format("{}: write failed: {}", path, std::strerror(errno)));
  }
}

/// A header as the first format framed it (length only), to name it rather than call it corrupt.
bool is_format1(const std::string& path, state::StateHeader& header) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  unsigned char len_bytes[4];
  std::string bytes;
  bool ok = std::fread(len_bytes, 1, 4, f) == 4 && le32(len_bytes) <= 4096;
  if (ok) {
    bytes.resize(le32(len_bytes));
    ok = std::fread(bytes.data(), 1, bytes.size(), f) == bytes.size() && header.ParseFromString(bytes) &&
         header.format_version() == 1;
  }
  std::fclose(f);
  return ok;
}

}  // namespace

RunLogShape run_log_shape(const ExperimentSpec& spec, const std::string& sweep_id) {
  return {sweep_id, static_cast<std::uint32_t>(spec.alpha_deg.size()), spec.runs(),
          static_cast<std::uint32_t>(outputs_per_run(spec))};
}

RunLog::RunLog(const std::string& dir, const RunLogShape& shape, const OnRecord& on_record, RunLogOptions options)
    : dir_(dir), path_((fs::path(dir) / "runs.log").string()), options_(options) {
  fs::create_directories(dir_);
  state::StateHeader expected;
  expected.set_format_version(kStateFormatVersion);
  expected.set_sweep_id(shape.sweep_id);
  expected.set_alphas(shape.alphas);
  expected.set_runs(shape.runs);
  expected.set_grid_points(shape.grid_points);
  long good_end = 0;
  std::error_code ec;
  const auto size = fs::file_size(path_, ec);
  if (std::FILE* in = ec ? nullptr : std::fopen(path_.c_str(), "rb")) {
    std::string bytes;
    state::StateHeader header;
    const Read h = read_record(in, bytes);
    if (state::StateHeader old; h != Read::kOk && h != Read::kEnd && is_format1(path_, old)) {
      std::fclose(in);
      throw InputError(fmt::format("{}: a run log of format 1 (sweep {}), from an older updraft; remove {} to start "
                                   "the sweep over",
                                   path_, old.sweep_id(), dir_));
    }
    // A header torn as it was first written leaves no more than a header's bytes; past
    // that, a length that runs off the end of the file is a corrupt one, with runs after it.
    const std::uint64_t header_bytes = 8 + expected.ByteSizeLong();
    if (h == Read::kCorrupt || (h == Read::kTorn && size > header_bytes) ||
        (h == Read::kOk && !header.ParseFromString(bytes))) {
      std::fclose(in);
      throw InputError(fmt::format("{}: the header is corrupt (length, CRC or contents); its {} bytes of runs are kept as "
                                   "they are: move the folder aside to start over",
                                   path_, size));
    }
    if (h == Read::kOk) {
      if (header.sweep_id() != shape.sweep_id || header.format_version() != kStateFormatVersion) {
        std::fclose(in);
        throw InputError(fmt::format("{}: holds the state of sweep {} (format {}), not of {}; remove it or choose another "
                                     "--out",
                                     path_, header.sweep_id(), header.format_version(), shape.sweep_id));
      }
      if (header.alphas() != shape.alphas || header.runs() != shape.runs || header.grid_points() != shape.grid_points) {
        std::fclose(in);
        throw InputError(fmt::format("{}: a log of {} alphas x {} runs x {} outputs, not {} x {} x {}", path_,
                                     header.alphas(), header.runs(), header.grid_points(), shape.alphas, shape.runs,
                                     shape.grid_points));
      }
      good_end = std::ftell(in);
      state::RunRecord rec;
      for (Read r; (r = read_record(in, bytes)) == Read::kOk;) {
        if (!rec.ParseFromString(bytes)) break;  // framed and checked, yet not a record: stop here too
        if (rec.alpha_index() < shape.alphas && rec.run_index() < shape.runs &&
            static_cast<std::size_t>(rec.output_size()) == shape.grid_points) {
          on_record(rec.alpha_index(), rec.run_index(), {rec.output().begin(), rec.output().end()});
        }
        good_end = std::ftell(in);
      }
    }
    // h == kEnd or kTorn within a header's bytes: an empty file, or a header torn as it was
    // first written (no run can follow it): made anew below.
    std::fclose(in);
  }
  if (good_end == 0) {
    file_ = std::fopen(path_.c_str(), "wb");
    if (!file_) throw std::runtime_error(fmt::format("{}: cannot create: {}", path_, std::strerror(errno)));
    write_record(file_, expected.SerializeAsString(), path_);
    flush();
    buffer_file();  // after the last step that can throw here: a FILE left open by a throw keeps its own buffer
  } else {
    // Cut a torn or corrupt tail, then append.
    cut_bytes_ = size - static_cast<std::uint64_t>(good_end);
    if (cut_bytes_ > 0 && truncate(path_.c_str(), good_end) != 0)
      throw std::runtime_error(fmt::format("{}: cannot truncate: {}", path_, std::strerror(errno)));
    file_ = std::fopen(path_.c_str(), "ab");
    if (!file_) throw std::runtime_error(fmt::format("{}: cannot open for append: {}", path_, std::strerror(errno)));
    buffer_file();
  }
}

void RunLog::buffer_file() {
  // A results sample is tens of kB of records (a run's outputs over a 400-point grid are
  // 3 kB), handed to the kernel at each flush(): in stdio's 4 kB pieces that was 5 000 write
  // calls per paper sweep. One buffer of 1 MiB makes it one or two per flush.
  stdio_buffer_.resize(1 << 20);
  std::setvbuf(file_, stdio_buffer_.data(), _IOFBF, stdio_buffer_.size());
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
  write_record(file_, buffer_, path_);
}

void RunLog::flush() {
  if (!file_) return;
  if (std::fflush(file_) != 0) throw std::runtime_error(fmt::format("{}: write failed: {}", path_, std::strerror(errno)));
  if (options_.sync && fdatasync(fileno(file_)) != 0)
    throw std::runtime_error(fmt::format("{}: fdatasync failed: {}", path_, std::strerror(errno)));
}

void RunLog::remove() {
  if (file_) std::fclose(file_);
  file_ = nullptr;
  fs::remove_all(dir_);
}

}  // namespace updraft::experiment
