#include "mcap/mcap.h"

#include <fmt/format.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>
#include <set>
#include <stdexcept>

#include "util/error.h"

namespace updraft::mcap {
namespace {

// ---- Little-endian encoding (spec: every integer is little-endian) ------------------------

void put_u8(std::string& out, std::uint8_t v) { out.push_back(static_cast<char>(v)); }
template <class T>
void put_le(std::string& out, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out.push_back(static_cast<char>((static_cast<std::uint64_t>(v) >> (8 * i)) & 0xFF));
}
void put_string(std::string& out, const std::string& s) {  // String: uint32 length, then bytes
  put_le<std::uint32_t>(out, static_cast<std::uint32_t>(s.size()));
  out += s;
}
void put_map(std::string& out, const std::map<std::string, std::string>& m) {  // Map: uint32 byte length
  std::string body;
  for (const auto& [k, v] : m) {
    put_string(body, k);
    put_string(body, v);
  }
  put_string(out, body);
}
std::string record_bytes(Op op, const std::string& body) {
  std::string out;
  out.reserve(9 + body.size());
  put_u8(out, static_cast<std::uint8_t>(op));
  put_le<std::uint64_t>(out, body.size());
  out += body;
  return out;
}
std::uint32_t crc_of(std::uint32_t crc, const char* data, std::size_t n) {
  // zlib's crc32 takes at most uInt bytes per call.
  while (n > 0) {
    const auto step = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
    crc = static_cast<std::uint32_t>(::crc32(crc, reinterpret_cast<const Bytef*>(data), step));
    data += step;
    n -= step;
  }
  return crc;
}

// ---- Decoding ------------------------------------------------------------------------

/// A problem inside one record's bytes; the reader adds the file and the record's offset.
struct Malformed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Reads fields from one record's body, refusing to run past its end.
class Cursor {
 public:
  Cursor(const char* data, std::size_t size, std::string what) : data_(data), size_(size), what_(std::move(what)) {}
  std::uint8_t u8() { return static_cast<std::uint8_t>(take(1)[0]); }
  std::uint16_t u16() { return le<std::uint16_t>(); }
  std::uint32_t u32() { return le<std::uint32_t>(); }
  std::uint64_t u64() { return le<std::uint64_t>(); }
  std::string str() {
    const auto n = u32();
    return std::string(take(n), n);
  }
  std::string bytes64() {
    const auto n = u64();
    return std::string(take(n), static_cast<std::size_t>(n));
  }
  std::string rest() {
    std::string r(data_ + at_, size_ - at_);
    at_ = size_;
    return r;
  }
  /// The body of a uint32-byte-length-prefixed map or array, as its own cursor.
  Cursor sub() {
    const auto n = u32();
    const char* p = take(n);
    return Cursor(p, n, what_);
  }
  bool done() const { return at_ >= size_; }

 private:
  template <class T>
  T le() {
    const char* p = take(sizeof(T));
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
    return static_cast<T>(v);
  }
  const char* take(std::uint64_t n) {
    if (n > size_ - at_) {
      throw Malformed(fmt::format("{} record: a field of {} bytes runs past the record's end ({} bytes left)", what_, n,
                                  size_ - at_));
    }
    const char* p = data_ + at_;
    at_ += static_cast<std::size_t>(n);
    return p;
  }
  const char* data_;
  std::size_t size_;
  std::size_t at_ = 0;
  std::string what_;
};

/// Chunks larger than this are refused rather than allocated: 1 GiB, far beyond what the
/// writer makes (chunk_bytes), so a corrupt size field cannot exhaust memory.
constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 30;

std::string decompress(const std::string& compression, const std::string& data, std::uint64_t uncompressed_size) {
  if (uncompressed_size > kMaxChunkBytes) {
    throw Malformed(fmt::format("chunk: uncompressed size {} bytes is over the {} this reader accepts", uncompressed_size,
                                kMaxChunkBytes));
  }
  if (compression.empty()) {
    if (data.size() != uncompressed_size) {
      throw Malformed(fmt::format("chunk: {} bytes of records where its header says {}", data.size(), uncompressed_size));
    }
    return data;
  }
  if (compression != "zstd") {
    throw Malformed(fmt::format("chunk: compression '{}' is not supported (this reader knows '' and 'zstd')", compression));
  }
  std::string out(static_cast<std::size_t>(uncompressed_size), '\0');
  const std::size_t n = ZSTD_decompress(out.data(), out.size(), data.data(), data.size());
  if (ZSTD_isError(n)) throw Malformed(fmt::format("chunk: zstd: {}", ZSTD_getErrorName(n)));
  if (n != uncompressed_size) {
    throw Malformed(fmt::format("chunk: zstd gave {} bytes where its header says {}", n, uncompressed_size));
  }
  return out;
}

Schema parse_schema(Cursor c) {
  Schema s;
  s.id = c.u16();
  s.name = c.str();
  s.encoding = c.str();
  s.data = c.str();  // uint32-prefixed bytes, the same framing as a string
  return s;
}

Channel parse_channel(Cursor c) {
  Channel ch;
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = c.str();
  ch.message_encoding = c.str();
  Cursor m = c.sub();
  while (!m.done()) {
    auto k = m.str();
    ch.metadata[k] = m.str();
  }
  return ch;
}

Message parse_message(Cursor c) {
  Message msg;
  msg.channel_id = c.u16();
  msg.sequence = c.u32();
  msg.log_time_ns = c.u64();
  msg.publish_time_ns = c.u64();
  msg.data = c.rest();
  return msg;
}

/// The indexes held against what they index. A message index (after its chunk) must list
/// exactly that chunk's messages of its channel, by log time and offset in the chunk's
/// records; a chunk index (in the summary) must name a chunk that is there, with its length,
/// time span, compression and sizes, and the message indexes read after it. Where the summary
/// indexes chunks, it indexes all of them. Both indexes are optional (spec), so a file
/// without them is whole; one that is wrong would send a reader that seeks by it astray.
class IndexCheck {
 public:
  using Entries = std::vector<std::pair<std::uint64_t, std::uint64_t>>;  ///< (log time, offset in the records)
  struct Chunk {
    std::uint64_t length = 0;  ///< the whole record, header included
    std::uint64_t start_ns = 0, end_ns = 0;
    std::string compression;
    std::uint64_t compressed_size = 0, uncompressed_size = 0;
    std::map<std::uint16_t, std::uint64_t> index_offsets;  ///< the message indexes read after it
    std::uint64_t index_length = 0;
  };

  /// A chunk at `offset`, with its messages per channel; their entries are kept until the
  /// next chunk (only its message indexes need them).
  void chunk(std::uint64_t offset, Chunk c, std::map<std::uint16_t, Entries> messages) {
    chunks_[offset] = std::move(c);
    last_ = offset;
    messages_ = std::move(messages);
    for (auto& [channel, entries] : messages_) std::sort(entries.begin(), entries.end());
  }

  void message_index(std::uint64_t offset, std::uint64_t record_length, Cursor c) {
    if (!last_) throw Malformed("a message index before any chunk");
    const std::uint16_t channel = c.u16();
    Entries listed;
    for (Cursor e = c.sub(); !e.done();) {
      const auto time_ns = e.u64();
      listed.emplace_back(time_ns, e.u64());
    }
    std::sort(listed.begin(), listed.end());
    Chunk& chunk = chunks_.at(*last_);
    if (!chunk.index_offsets.emplace(channel, offset).second) {
      throw Malformed(fmt::format("a second message index of channel {} for the chunk at byte {}", channel, *last_));
    }
    chunk.index_length += record_length;
    const Entries& held = messages_[channel];
    if (listed != held) {
      const auto [l, h] = std::mismatch(listed.begin(), listed.end(), held.begin(), held.end());
      throw Malformed(fmt::format(
          "message index of channel {}: {} entries for the {} message(s) of the chunk at byte {}; first difference: {}",
          channel, listed.size(), held.size(), *last_,
          l == listed.end() ? fmt::format("the chunk's message at log time {} is not listed", h->first)
                            : fmt::format("log time {} at offset {}, where the chunk has {}", l->first, l->second,
                                          h == held.end() ? std::string("no more messages")
                                                          : fmt::format("log time {} at offset {}", h->first, h->second))));
    }
  }

  void chunk_index(Cursor c) {
    Chunk said;
    said.start_ns = c.u64();
    said.end_ns = c.u64();
    const std::uint64_t at = c.u64();
    said.length = c.u64();
    for (Cursor m = c.sub(); !m.done();) {
      const auto channel = m.u16();
      said.index_offsets[channel] = m.u64();
    }
    said.index_length = c.u64();
    said.compression = c.str();
    said.compressed_size = c.u64();
    said.uncompressed_size = c.u64();
    const auto it = chunks_.find(at);
    if (it == chunks_.end()) throw Malformed(fmt::format("chunk index: no chunk starts at byte {}", at));
    const Chunk& is = it->second;
    const auto differs = [&](const char* what, auto a, auto b) {
      if (a != b) throw Malformed(fmt::format("chunk index of the chunk at byte {}: {} {}, where the chunk has {}", at, what, a, b));
    };
    differs("length", said.length, is.length);
    differs("message start time", said.start_ns, is.start_ns);
    differs("message end time", said.end_ns, is.end_ns);
    differs("compression", said.compression, is.compression);
    differs("compressed size", said.compressed_size, is.compressed_size);
    differs("uncompressed size", said.uncompressed_size, is.uncompressed_size);
    if (!said.index_offsets.empty()) {  // a writer that wrote no message indexes names none
      for (const auto& [channel, offset] : said.index_offsets) {
        const auto read = is.index_offsets.find(channel);
        if (read == is.index_offsets.end() || read->second != offset) {
          throw Malformed(fmt::format("chunk index of the chunk at byte {}: channel {}'s message index at byte {}, where "
                                      "{}",
                                      at, channel, offset,
                                      read == is.index_offsets.end() ? std::string("the chunk has none")
                                                                     : fmt::format("it is at byte {}", read->second)));
        }
      }
      differs("message index length", said.index_length, is.index_length);
    }
    if (!indexed_.insert(at).second) throw Malformed(fmt::format("a second chunk index of the chunk at byte {}", at));
  }

  /// At the footer: where the summary indexes chunks, every chunk is indexed.
  void complete() const {
    if (indexed_.empty() || indexed_.size() == chunks_.size()) return;
    for (const auto& [offset, c] : chunks_) {
      if (!indexed_.count(offset)) {
        throw Malformed(fmt::format("the summary indexes {} of the {} chunks; the chunk at byte {} has no chunk index",
                                    indexed_.size(), chunks_.size(), offset));
      }
    }
  }

 private:
  std::map<std::uint64_t, Chunk> chunks_;
  std::optional<std::uint64_t> last_;
  std::map<std::uint16_t, Entries> messages_;  ///< the last chunk's
  std::set<std::uint64_t> indexed_;
};

Statistics parse_statistics(Cursor c) {
  Statistics s;
  s.message_count = c.u64();
  s.schema_count = c.u16();
  s.channel_count = c.u32();
  c.u32();  // attachments
  c.u32();  // metadata
  s.chunk_count = c.u32();
  s.message_start_time_ns = c.u64();
  s.message_end_time_ns = c.u64();
  Cursor m = c.sub();
  while (!m.done()) {
    const auto id = m.u16();
    s.channel_message_counts[id] = m.u64();
  }
  return s;
}

std::string op_name(std::uint8_t op) {
  static const char* const names[] = {"",           "header",         "footer",          "schema",     "channel",
                                      "message",    "chunk",          "message index",   "chunk index", "attachment",
                                      "attachment index", "statistics", "metadata",    "metadata index",
                                      "summary offset", "data end"};
  return op < 16 && op > 0 ? names[op] : fmt::format("0x{:02x}", op);
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

// ---- Writer --------------------------------------------------------------------------

struct Writer::ChunkIndex {
  std::uint64_t start_ns, end_ns, chunk_offset, chunk_length;
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length;
  std::string compression;
  std::uint64_t compressed_size, uncompressed_size;
};

Writer::Writer(const std::string& path, WriterOptions options) : path_(path), options_(std::move(options)) {
  if (!options_.compression.empty() && options_.compression != "zstd") {
    throw InputError(fmt::format("{}: compression '{}' is not one this writer makes ('zstd' or '')", path,
                                 options_.compression));
  }
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) throw InputError(fmt::format("{}: cannot create: {}", path, std::strerror(errno)));
  put(std::string(kMagic, sizeof kMagic));
  std::string header;
  put_string(header, options_.profile);
  put_string(header, options_.library);
  record(Op::kHeader, header);
  std::fflush(file_);
}

Writer::~Writer() {
  if (!file_) return;
  try {
    close();
  } catch (const std::exception&) {
    // A destructor cannot throw; the file keeps every chunk written before.
  }
}

void Writer::put(const std::string& bytes) {
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    throw std::runtime_error(fmt::format("{}: write failed: {}", path_, std::strerror(errno)));
  }
  if (in_data_section_) data_crc_ = crc_of(data_crc_, bytes.data(), bytes.size());
  offset_ += bytes.size();
}

void Writer::record(Op op, const std::string& body) { put(record_bytes(op, body)); }

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding, const std::string& data) {
  if (schemas_.size() >= 0xFFFF) throw std::runtime_error(fmt::format("{}: more than 65535 schemas", path_));
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), name, encoding, data};
  std::string body;
  put_le<std::uint16_t>(body, s.id);
  put_string(body, s.name);
  put_string(body, s.encoding);
  put_string(body, s.data);
  record(Op::kSchema, body);
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                  const std::map<std::string, std::string>& metadata) {
  if (channels_.size() >= 0xFFFF) throw std::runtime_error(fmt::format("{}: more than 65535 channels", path_));
  if (schema_id > schemas_.size()) throw std::logic_error(fmt::format("channel {}: no schema {}", topic, schema_id));
  Channel ch{static_cast<std::uint16_t>(channels_.size() + 1), schema_id, topic, message_encoding, metadata};
  std::string body;
  put_le<std::uint16_t>(body, ch.id);
  put_le<std::uint16_t>(body, ch.schema_id);
  put_string(body, ch.topic);
  put_string(body, ch.message_encoding);
  put_map(body, ch.metadata);
  record(Op::kChannel, body);
  channels_.push_back(std::move(ch));
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return channels_.back().id;
}

void Writer::write(const Message& message) {
  if (message.channel_id == 0 || message.channel_id > channels_.size()) {
    throw std::logic_error(fmt::format("message on channel {}, which was never added", message.channel_id));
  }
  std::string body;
  body.reserve(22 + message.data.size());
  put_le<std::uint16_t>(body, message.channel_id);
  put_le<std::uint32_t>(body, message.sequence);
  put_le<std::uint64_t>(body, message.log_time_ns);
  put_le<std::uint64_t>(body, message.publish_time_ns);
  body += message.data;
  if (chunk_.empty()) {
    chunk_start_ns_ = message.log_time_ns;
    chunk_end_ns_ = message.log_time_ns;
  }
  chunk_index_[message.channel_id].emplace_back(message.log_time_ns, chunk_.size());
  chunk_ += record_bytes(Op::kMessage, body);
  chunk_start_ns_ = std::min(chunk_start_ns_, message.log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, message.log_time_ns);
  if (stats_.message_count == 0) {
    stats_.message_start_time_ns = message.log_time_ns;
    stats_.message_end_time_ns = message.log_time_ns;
  }
  stats_.message_start_time_ns = std::min(stats_.message_start_time_ns, message.log_time_ns);
  stats_.message_end_time_ns = std::max(stats_.message_end_time_ns, message.log_time_ns);
  ++stats_.message_count;
  ++stats_.channel_message_counts[message.channel_id];
  if (chunk_.size() >= options_.chunk_bytes) end_chunk();
}

void Writer::end_chunk() {
  if (!file_ || chunk_.empty()) return;
  std::string stored;
  if (options_.compression == "zstd") {
    stored.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compress(stored.data(), stored.size(), chunk_.data(), chunk_.size(), 3);
    if (ZSTD_isError(n)) throw std::runtime_error(fmt::format("{}: zstd: {}", path_, ZSTD_getErrorName(n)));
    stored.resize(n);
  } else {
    stored = chunk_;
  }
  ChunkIndex index{chunk_start_ns_, chunk_end_ns_, offset_, 0, {}, 0, options_.compression, stored.size(), chunk_.size()};
  std::string body;
  put_le<std::uint64_t>(body, chunk_start_ns_);
  put_le<std::uint64_t>(body, chunk_end_ns_);
  put_le<std::uint64_t>(body, chunk_.size());
  put_le<std::uint32_t>(body, crc_of(0, chunk_.data(), chunk_.size()));
  put_string(body, options_.compression);
  put_le<std::uint64_t>(body, stored.size());
  body += stored;
  record(Op::kChunk, body);
  index.chunk_length = offset_ - index.chunk_offset;
  const std::uint64_t indexes_start = offset_;
  for (auto& [channel, entries] : chunk_index_) {
    std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::string entries_body;
    for (const auto& [time_ns, at] : entries) {
      put_le<std::uint64_t>(entries_body, time_ns);
      put_le<std::uint64_t>(entries_body, at);
    }
    std::string index_body;
    put_le<std::uint16_t>(index_body, channel);
    put_string(index_body, entries_body);
    index.message_index_offsets[channel] = offset_;
    record(Op::kMessageIndex, index_body);
  }
  index.message_index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  if (std::fflush(file_) != 0) throw std::runtime_error(fmt::format("{}: write failed: {}", path_, std::strerror(errno)));
}

void Writer::close() {
  if (!file_) return;
  try {
    finish();
  } catch (...) {
    std::fclose(file_);  // once: the destructor then has nothing left to close
    file_ = nullptr;
    throw;
  }
}

void Writer::finish() {
  end_chunk();
  // Data End: the CRC of every byte before it, magic included.
  std::string data_end;
  put_le<std::uint32_t>(data_end, data_crc_);
  in_data_section_ = false;
  record(Op::kDataEnd, data_end);

  // The summary: groups of schemas, channels, statistics and chunk indexes, and where each
  // group starts (the summary offsets).
  const std::uint64_t summary_start = offset_;
  std::string summary;
  std::vector<std::tuple<Op, std::uint64_t, std::uint64_t>> groups;
  const auto group = [&](Op op, const std::vector<std::string>& bodies) {
    if (bodies.empty()) return;
    const std::uint64_t start = summary_start + summary.size();
    for (const auto& b : bodies) summary += record_bytes(op, b);
    groups.emplace_back(op, start, summary_start + summary.size() - start);
  };
  std::vector<std::string> bodies;
  for (const auto& s : schemas_) {
    std::string b;
    put_le<std::uint16_t>(b, s.id);
    put_string(b, s.name);
    put_string(b, s.encoding);
    put_string(b, s.data);
    bodies.push_back(std::move(b));
  }
  group(Op::kSchema, bodies);
  bodies.clear();
  for (const auto& ch : channels_) {
    std::string b;
    put_le<std::uint16_t>(b, ch.id);
    put_le<std::uint16_t>(b, ch.schema_id);
    put_string(b, ch.topic);
    put_string(b, ch.message_encoding);
    put_map(b, ch.metadata);
    bodies.push_back(std::move(b));
  }
  group(Op::kChannel, bodies);
  {
    std::string b;
    put_le<std::uint64_t>(b, stats_.message_count);
    put_le<std::uint16_t>(b, stats_.schema_count);
    put_le<std::uint32_t>(b, stats_.channel_count);
    put_le<std::uint32_t>(b, 0);  // attachments
    put_le<std::uint32_t>(b, 0);  // metadata
    put_le<std::uint32_t>(b, stats_.chunk_count);
    put_le<std::uint64_t>(b, stats_.message_start_time_ns);
    put_le<std::uint64_t>(b, stats_.message_end_time_ns);
    std::string counts;
    for (const auto& [id, n] : stats_.channel_message_counts) {
      put_le<std::uint16_t>(counts, id);
      put_le<std::uint64_t>(counts, n);
    }
    put_string(b, counts);
    group(Op::kStatistics, {b});
  }
  bodies.clear();
  for (const auto& ci : chunk_indexes_) {
    std::string b;
    put_le<std::uint64_t>(b, ci.start_ns);
    put_le<std::uint64_t>(b, ci.end_ns);
    put_le<std::uint64_t>(b, ci.chunk_offset);
    put_le<std::uint64_t>(b, ci.chunk_length);
    std::string offsets;
    for (const auto& [id, at] : ci.message_index_offsets) {
      put_le<std::uint16_t>(offsets, id);
      put_le<std::uint64_t>(offsets, at);
    }
    put_string(b, offsets);
    put_le<std::uint64_t>(b, ci.message_index_length);
    put_string(b, ci.compression);
    put_le<std::uint64_t>(b, ci.compressed_size);
    put_le<std::uint64_t>(b, ci.uncompressed_size);
    bodies.push_back(std::move(b));
  }
  group(Op::kChunkIndex, bodies);
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const auto& [op, start, length] : groups) {
    std::string b;
    put_u8(b, static_cast<std::uint8_t>(op));
    put_le<std::uint64_t>(b, start);
    put_le<std::uint64_t>(b, length);
    summary += record_bytes(Op::kSummaryOffset, b);
  }
  // Footer: its summary CRC covers the summary, the summary offsets and the footer up to
  // (not including) the CRC itself.
  std::string footer;
  put_u8(footer, static_cast<std::uint8_t>(Op::kFooter));
  put_le<std::uint64_t>(footer, 8 + 8 + 4);
  put_le<std::uint64_t>(footer, summary_start);
  put_le<std::uint64_t>(footer, summary_offset_start);
  std::uint32_t crc = crc_of(0, summary.data(), summary.size());
  crc = crc_of(crc, footer.data(), footer.size());
  put_le<std::uint32_t>(footer, crc);
  put(summary);
  put(footer);
  put(std::string(kMagic, sizeof kMagic));
  std::FILE* file = file_;
  file_ = nullptr;
  const bool flushed = std::fflush(file) == 0;
  const bool closed = std::fclose(file) == 0;
  if (!flushed || !closed) throw std::runtime_error(fmt::format("{}: write failed: {}", path_, std::strerror(errno)));
}

// ---- Reader --------------------------------------------------------------------------

namespace {

/// One pass over an MCAP file: every record checked as it comes (the spec's layout, CRCs,
/// indexes against what they index), schemas, channels and messages handed over in order.
class Reading {
 public:
  Reading(const std::string& path, const ReadCallbacks& callbacks) : path_(path), callbacks_(callbacks) {}

  Scan run() {
    open();
    std::uint64_t at = sizeof kMagic;
    std::string body;
    while (true) {
      if (at == size_) return fail(at, "the file ends without a footer (truncated, for example by a killed recorder)");
      if (size_ - at < 9) return fail(at, fmt::format("truncated record header ({} bytes left of 9)", size_ - at));
      char head[9];
      if (std::fread(head, 1, 9, file_.get()) != 9) return fail(at, "read failed");
      Cursor hc(head, 9, "record header");
      const std::uint8_t op = hc.u8();
      const std::uint64_t length = hc.u64();
      if (length > size_ - at - 9) {
        return fail(at, fmt::format("{} record of {} bytes, but the file ends {} bytes after its header (truncated)",
                                    op_name(op), length, size_ - at - 9));
      }
      body.resize(static_cast<std::size_t>(length));
      if (length > 0 && std::fread(body.data(), 1, body.size(), file_.get()) != body.size()) return fail(at, "read failed");
      const std::uint64_t record_at = at;
      at += 9 + length;
      if (!seen_header_ && op != static_cast<std::uint8_t>(Op::kHeader)) {
        return fail(record_at, fmt::format("the first record is a {} record, not the header", op_name(op)));
      }
      const std::uint32_t crc_before = data_crc_;
      if (in_data_) data_crc_ = crc_of(crc_of(data_crc_, head, 9), body.data(), body.size());
      try {
        Cursor c(body.data(), body.size(), op_name(op));
        std::vector<std::function<void()>> ready;
        if (static_cast<Op>(op) == Op::kFooter) {
          footer(c, record_at, at);
          return scan_;
        }
        record(op, c, length, record_at, crc_before, ready);
        for (const auto& hand_over : ready) hand_over();
      } catch (const Malformed& e) {
        return fail(record_at, e.what());
      }
    }
  }

 private:
  void open() {
    file_.reset(std::fopen(path_.c_str(), "rb"));
    if (!file_) throw InputError(fmt::format("{}: cannot open: {}", path_, std::strerror(errno)));
    std::fseek(file_.get(), 0, SEEK_END);
    size_ = static_cast<std::uint64_t>(std::ftell(file_.get()));
    std::fseek(file_.get(), 0, SEEK_SET);
    char magic[sizeof kMagic];
    if (size_ < sizeof kMagic || std::fread(magic, 1, sizeof magic, file_.get()) != sizeof magic ||
        std::memcmp(magic, kMagic, sizeof magic) != 0) {
      throw InputError(fmt::format("{}: not an MCAP file (it does not begin with the MCAP magic bytes)", path_));
    }
    data_crc_ = crc_of(0, magic, sizeof magic);
  }

  Scan fail(std::uint64_t offset, const std::string& what) {
    scan_.error = fmt::format("{}: at byte {}: {}", path_, offset, what);
    return scan_;
  }

  /// Every record but the footer, at the top level.
  void record(std::uint8_t op, Cursor c, std::uint64_t length, std::uint64_t record_at, std::uint32_t crc_before,
              std::vector<std::function<void()>>& ready) {
    switch (static_cast<Op>(op)) {
      case Op::kHeader:
        if (seen_header_) throw Malformed("a second header record");
        seen_header_ = true;
        c.str();
        c.str();
        break;
      case Op::kSchema:
      case Op::kChannel:
      case Op::kMessage:
        if (in_data_) take(op, c, ready, false);
        break;
      case Op::kChunk:
        if (!in_data_) throw Malformed("a chunk after the data section's end");
        read_chunk(c, length, record_at, ready);
        break;
      case Op::kMessageIndex:
        if (in_data_) indexes_.message_index(record_at, 9 + length, c);
        break;
      case Op::kChunkIndex:
        indexes_.chunk_index(c);
        break;
      case Op::kDataEnd: {
        const auto crc = c.u32();
        if (crc != 0 && crc != crc_before) {
          throw Malformed(fmt::format("data section CRC mismatch: its bytes give 0x{:08x}, the data end says 0x{:08x}",
                                      crc_before, crc));
        }
        in_data_ = false;
        break;
      }
      case Op::kStatistics:
        scan_.statistics = parse_statistics(c);
        break;
      default:
        if (op == 0) throw Malformed("a record with opcode 0x00, which is invalid (garbage in place of records?)");
        break;  // summary offsets and other records this reader does not use
    }
  }

  /// Schemas, channels and messages, in or out of chunks: checked, then handed over.
  void take(std::uint8_t op, Cursor body, std::vector<std::function<void()>>& out, bool chunked) {
    switch (static_cast<Op>(op)) {
      case Op::kSchema: {
        auto s = parse_schema(body);
        if (s.id == 0) break;  // reserved for "no schema": readers ignore such a record (spec)
        if (const auto it = schemas_.find(s.id); it != schemas_.end()) {
          if (it->second.name != s.name || it->second.encoding != s.encoding || it->second.data != s.data) {
            throw Malformed(fmt::format("schema {} defined twice, differently ('{}', then '{}')", s.id, it->second.name, s.name));
          }
          break;  // a repeat of one already handed over
        }
        schemas_[s.id] = s;
        out.emplace_back([this, s] {
          if (callbacks_.on_schema) callbacks_.on_schema(s);
        });
        break;
      }
      case Op::kChannel: {
        auto ch = parse_channel(body);
        if (ch.schema_id != 0 && !schemas_.count(ch.schema_id)) {
          throw Malformed(fmt::format("channel {} ('{}') names schema {}, which no record before it defines", ch.id,
                                      ch.topic, ch.schema_id));
        }
        if (const auto it = channels_.find(ch.id); it != channels_.end()) {
          if (it->second.topic != ch.topic || it->second.schema_id != ch.schema_id ||
              it->second.message_encoding != ch.message_encoding || it->second.metadata != ch.metadata) {
            throw Malformed(fmt::format("channel {} defined twice, differently ('{}', then '{}')", ch.id, it->second.topic, ch.topic));
          }
          break;
        }
        channels_[ch.id] = ch;
        out.emplace_back([this, ch] {
          if (callbacks_.on_channel) callbacks_.on_channel(ch);
        });
        break;
      }
      case Op::kMessage: {
        auto msg = parse_message(body);
        if (!channels_.count(msg.channel_id)) {
          throw Malformed(fmt::format("message on channel {}, which no record before it defines", msg.channel_id));
        }
        out.emplace_back([this, m = std::move(msg)] {
          ++scan_.messages;
          if (callbacks_.on_message) callbacks_.on_message(m);
        });
        break;
      }
      case Op::kMessageIndex:
      case Op::kChunkIndex:
      case Op::kSummaryOffset:
        break;  // inside a chunk, where the spec has none: nothing seeks by them there
      default:
        if (op == 0) throw Malformed("a record with opcode 0x00, which is invalid (garbage in place of records?)");
        if (op < 0x80 && chunked) throw Malformed(fmt::format("a {} record inside a chunk", op_name(op)));
        break;  // private records (0x80 and up) and others this reader does not use
    }
  }

  /// A chunk: its records decompressed, checked against its CRC and its header's times,
  /// taken, and kept for the indexes to be checked against.
  void read_chunk(Cursor c, std::uint64_t length, std::uint64_t record_at, std::vector<std::function<void()>>& ready) {
    IndexCheck::Chunk chunk;
    chunk.length = 9 + length;
    chunk.start_ns = c.u64();
    chunk.end_ns = c.u64();
    const auto uncompressed_size = c.u64();
    const auto crc = c.u32();
    const auto compression = c.str();
    const auto stored = c.bytes64();
    chunk.compression = compression;
    chunk.compressed_size = stored.size();
    chunk.uncompressed_size = uncompressed_size;
    const auto records = decompress(compression, stored, uncompressed_size);
    if (crc != 0 && crc_of(0, records.data(), records.size()) != crc) {
      throw Malformed(fmt::format("chunk CRC mismatch: its records give 0x{:08x}, the chunk says 0x{:08x}",
                                  crc_of(0, records.data(), records.size()), crc));
    }
    std::map<std::uint16_t, IndexCheck::Entries> messages;
    std::uint64_t first_ns = UINT64_MAX, last_ns = 0;
    std::size_t in = 0;
    while (in < records.size()) {
      Cursor rc(records.data() + in, records.size() - in, "chunked record");
      const std::uint8_t inner = rc.u8();
      const std::uint64_t n = rc.u64();
      if (n > records.size() - in - 9) {
        throw Malformed(fmt::format("chunk: its {} record at {} runs past the chunk's end", op_name(inner), in));
      }
      const Cursor inner_body(records.data() + in + 9, static_cast<std::size_t>(n), op_name(inner));
      take(inner, inner_body, ready, true);
      if (static_cast<Op>(inner) == Op::kMessage) {
        Cursor m = inner_body;  // parsed whole by take: these fields are there
        const auto channel = m.u16();
        m.u32();
        const auto log_time_ns = m.u64();
        messages[channel].emplace_back(log_time_ns, in);
        first_ns = std::min(first_ns, log_time_ns);
        last_ns = std::max(last_ns, log_time_ns);
      }
      in += 9 + static_cast<std::size_t>(n);
    }
    if (!messages.empty() && (chunk.start_ns != first_ns || chunk.end_ns != last_ns)) {
      throw Malformed(fmt::format("chunk: its messages span log times {} to {}, where its header says {} to {}",
                                  first_ns, last_ns, chunk.start_ns, chunk.end_ns));
    }
    indexes_.chunk(record_at, std::move(chunk), std::move(messages));
    ++scan_.chunks;
  }

  /// The footer: the summary's CRC, the indexes complete, and the closing magic bytes.
  void footer(Cursor c, std::uint64_t record_at, std::uint64_t at) {
    const auto summary_start = c.u64();
    c.u64();
    const auto crc = c.u32();
    if (summary_start != 0 && crc != 0) {
      if (summary_start > record_at) throw Malformed("footer: its summary starts after the footer");
      // From the summary's start through the footer's field before its CRC.
      const std::uint64_t span = record_at + 9 + 16 - summary_start;
      std::string bytes(static_cast<std::size_t>(span), '\0');
      std::fseek(file_.get(), static_cast<long>(summary_start), SEEK_SET);
      if (std::fread(bytes.data(), 1, bytes.size(), file_.get()) != bytes.size()) throw Malformed("footer: read failed");
      std::fseek(file_.get(), static_cast<long>(at), SEEK_SET);
      const auto got = crc_of(0, bytes.data(), bytes.size());
      if (got != crc) {
        throw Malformed(fmt::format("summary CRC mismatch: its bytes give 0x{:08x}, the footer says 0x{:08x}", got, crc));
      }
    }
    if (in_data_) throw Malformed("a footer before the data section's end (no data end record)");
    indexes_.complete();
    scan_.has_summary = summary_start != 0 && crc != 0;
    char tail[sizeof kMagic];
    if (size_ - at != sizeof kMagic || std::fread(tail, 1, sizeof tail, file_.get()) != sizeof tail ||
        std::memcmp(tail, kMagic, sizeof tail) != 0) {
      fail(at, "the footer is not followed by the closing magic bytes and the end of the file");
    }
  }

  const std::string path_;
  const ReadCallbacks& callbacks_;
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::uint64_t size_ = 0;
  Scan scan_;
  std::uint32_t data_crc_ = 0;
  bool in_data_ = true;
  bool seen_header_ = false;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  IndexCheck indexes_;
};

}  // namespace

Scan read(const std::string& path, const ReadCallbacks& callbacks) { return Reading(path, callbacks).run(); }

}  // namespace updraft::mcap
