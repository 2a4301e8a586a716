#pragma once
/// MCAP (https://mcap.dev/spec, major version 0), the container ros2 bag and Foxglove
/// record into: a writer of chunked, indexed files with a summary and CRCs, and a reader
/// that checks them. No C++ MCAP library is packaged in Debian; this is the part of the
/// format updraft writes and reads, from the spec. Pure: files and bytes, nothing of DDS.
///
/// The writer ends a chunk when it is full or when it is told to (end_chunk), and each
/// chunk reaches the file whole with its message indexes: a writer killed mid-recording
/// leaves a file whose every chunk but the open one a reader can still recover.

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace updraft::mcap {

/// The eight bytes an MCAP file begins and ends with.
inline constexpr char kMagic[8] = {'\x89', 'M', 'C', 'A', 'P', '0', '\r', '\n'};

/// Record opcodes (spec, "Records").
enum class Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

struct Schema {
  std::uint16_t id = 0;  ///< 1..65535 (0 means "no schema" and is never a record)
  std::string name;      ///< "updraft::msg::ThermalDetection", "foxglove.LocationFix"
  std::string encoding;  ///< "omgidl", "jsonschema", ...
  std::string data;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  ///< "cdr", "json", ...
  std::map<std::string, std::string> metadata;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;      ///< when it was recorded (ns since 1970)
  std::uint64_t publish_time_ns = 0;  ///< when its writer stamped it
  std::string data;
};

/// The Statistics record's counts, as written or as read.
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct WriterOptions {
  std::string profile;               ///< the Header's profile ("" = none of the well-known ones)
  std::string library = "updraft";
  std::string compression = "zstd";  ///< "zstd" or "" (chunks stored as they are)
  std::size_t chunk_bytes = 1 << 20;  ///< a chunk ends once its records reach this size
};

/// Writes one MCAP file. Schemas and channels go into the data section when they are added,
/// messages into chunks; close() (or the destructor) writes the last chunk, the summary
/// (schemas, channels, statistics, chunk indexes), the summary offsets and the footer.
class Writer {
 public:
  /// Creates (truncates) `path`; throws InputError naming it when it cannot.
  Writer(const std::string& path, WriterOptions options = {});
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  std::uint16_t add_schema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  /// Adds a message to the open chunk (its channel must have been added); ends the chunk
  /// when it is full.
  void write(const Message& message);
  /// Writes the open chunk, if any, with its message indexes, and flushes the file.
  void end_chunk();
  /// Finishes the file; throws std::runtime_error when the disk refuses it.
  void close();

  const Statistics& statistics() const { return stats_; }
  std::uint64_t bytes_written() const { return offset_; }

 private:
  struct ChunkIndex;
  void finish();
  void put(const std::string& bytes);  ///< to the file, counted and (before DataEnd) into the data CRC
  void record(Op op, const std::string& body);

  std::string path_;
  WriterOptions options_;
  std::FILE* file_ = nullptr;
  std::uint64_t offset_ = 0;
  std::uint32_t data_crc_ = 0;
  bool in_data_section_ = true;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  Statistics stats_;
  // The open chunk: its records, time span and each channel's (log time, offset) index.
  std::string chunk_;
  std::uint64_t chunk_start_ns_ = 0;
  std::uint64_t chunk_end_ns_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::vector<ChunkIndex> chunk_indexes_;
};

/// What a reader found in a file.
struct Scan {
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  bool has_summary = false;      ///< a footer pointed at a summary whose CRC checked out
  std::optional<Statistics> statistics;  ///< from the summary
  /// Empty when the file is whole and every CRC matched; otherwise the first problem, one
  /// line that names the file and the byte offset ("f.mcap: at byte 1234: chunk CRC ...").
  std::string error;
};

struct ReadCallbacks {
  std::function<void(const Schema&)> on_schema;
  std::function<void(const Channel&)> on_channel;
  std::function<void(const Message&)> on_message;
};

/// Reads `path` from the start, record by record, and hands each schema, channel and
/// message over in file order. A chunk's messages are handed over only after its CRC and
/// decompression checked out, so what arrives is valid; reading stops at the first problem
/// (a truncated record, a bad CRC, a message on an unknown channel, garbage, an index that
/// does not match what it indexes: a message index not listing its chunk's messages, a
/// chunk index naming no chunk or another span, size or message index, a chunk left out of
/// the summary's indexes), which the result names. Throws InputError only when the file cannot be opened or is not MCAP.
Scan read(const std::string& path, const ReadCallbacks& callbacks);

}  // namespace updraft::mcap
