#include "mcap/mcap.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "support/subprocess.h"
#include "util/error.h"

namespace updraft::mcap {
namespace {

namespace fs = std::filesystem;

struct Read {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<Message> messages;
  Scan scan;
};

Read read_all(const std::string& path) {
  Read r;
  r.scan = read(path, {[&](const Schema& s) { r.schemas.push_back(s); }, [&](const Channel& c) { r.channels.push_back(c); },
                       [&](const Message& m) { r.messages.push_back(m); }});
  return r;
}

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}
void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

/// The offset and length of every chunk record of a file, found by walking its records.
std::vector<std::pair<std::size_t, std::size_t>> chunks_of(const std::string& b) {
  std::vector<std::pair<std::size_t, std::size_t>> out;
  for (std::size_t at = 8; at + 9 <= b.size();) {
    std::uint64_t length = 0;
    for (int i = 7; i >= 0; --i) length = (length << 8) | static_cast<unsigned char>(b[at + 1 + i]);
    if (b[at] == '\x06') out.emplace_back(at, 9 + length);
    if (b[at] == '\x0f') break;
    at += 9 + length;
  }
  return out;
}

/// The offset of every record with opcode `op`, data and summary sections alike.
std::vector<std::size_t> records_of(const std::string& b, char op) {
  std::vector<std::size_t> out;
  for (std::size_t at = 8; at + 9 <= b.size();) {
    std::uint64_t length = 0;
    for (int i = 7; i >= 0; --i) length = (length << 8) | static_cast<unsigned char>(b[at + 1 + i]);
    if (b[at] == op) out.push_back(at);
    if (b[at] == '\x02') break;  // the footer
    at += 9 + length;
  }
  return out;
}

/// Adds `delta` to the little-endian uint64 at `at`.
void bump_u64(std::string& b, std::size_t at, int delta) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + static_cast<std::size_t>(i)]);
  v += static_cast<std::uint64_t>(delta);
  for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}

/// A recording of two channels, `n` messages each, with payloads that differ per message;
/// small chunks so that it has several.
void write_sample(const std::string& path, int n, const std::string& compression, bool close = true) {
  Writer w(path, {"", "updraft-test", compression, 4096});
  const auto idl = w.add_schema("updraft::msg::ThermalDetection", "omgidl", "module updraft { };");
  const auto json = w.add_schema("foxglove.LocationFix", "jsonschema", R"({"type":"object"})");
  const auto a = w.add_channel(idl, "updraft/detections", "cdr", {{"partition", ""}});
  const auto b = w.add_channel(json, "/updraft/location", "json");
  for (int i = 0; i < n; ++i) {
    w.write({a, static_cast<std::uint32_t>(i), 1000u + 10u * i, 990u + 10u * i, std::string(40 + i % 7, static_cast<char>('a' + i % 26))});
    w.write({b, static_cast<std::uint32_t>(i), 1005u + 10u * i, 1000u + 10u * i, R"({"latitude":)" + std::to_string(i) + "}"});
  }
  if (close) w.close();
}

class McapTest : public ::testing::TestWithParam<std::string> {
 protected:
  test::TempDir dir_;
  std::string path_ = dir_.path() + "/r.mcap";
};

TEST_P(McapTest, WhatIsWrittenIsReadBackWithItsSummary) {
  // GIVEN a recording of 500 messages on each of two channels, in chunks of 4 kB
  write_sample(path_, 500, GetParam());
  // WHEN it is read
  const Read r = read_all(path_);
  // THEN it is whole, every message comes back in order, and the summary counts them
  EXPECT_EQ(r.scan.error, "");
  EXPECT_TRUE(r.scan.has_summary);
  ASSERT_EQ(r.schemas.size(), 2u);
  EXPECT_EQ(r.schemas[0].name, "updraft::msg::ThermalDetection");
  EXPECT_EQ(r.schemas[1].encoding, "jsonschema");
  ASSERT_EQ(r.channels.size(), 2u);
  EXPECT_EQ(r.channels[0].topic, "updraft/detections");
  EXPECT_EQ(r.channels[0].metadata.at("partition"), "");
  ASSERT_EQ(r.messages.size(), 1000u);
  for (int i = 0; i < 500; ++i) {
    const auto& m = r.messages[2 * i];
    EXPECT_EQ(m.channel_id, 1);
    EXPECT_EQ(m.sequence, static_cast<std::uint32_t>(i));
    EXPECT_EQ(m.log_time_ns, 1000u + 10u * i);
    EXPECT_EQ(m.publish_time_ns, 990u + 10u * i);
    EXPECT_EQ(m.data, std::string(40 + i % 7, static_cast<char>('a' + i % 26)));
    EXPECT_EQ(r.messages[2 * i + 1].data, R"({"latitude":)" + std::to_string(i) + "}");
  }
  EXPECT_GT(r.scan.chunks, 5u);
  ASSERT_TRUE(r.scan.statistics);
  EXPECT_EQ(r.scan.statistics->message_count, 1000u);
  EXPECT_EQ(r.scan.statistics->chunk_count, r.scan.chunks);
  EXPECT_EQ(r.scan.statistics->channel_message_counts.at(2), 500u);
  EXPECT_EQ(r.scan.statistics->message_start_time_ns, 1000u);
  EXPECT_EQ(r.scan.statistics->message_end_time_ns, 1005u + 10u * 499);
}

TEST_P(McapTest, AFileCutMidChunkGivesEveryWholeChunkAndNamesTheOffset) {
  // GIVEN a recording whose writer died: the file ends part-way into a chunk
  write_sample(path_, 500, GetParam());
  const std::string whole = bytes_of(path_);
  const Read all = read_all(path_);
  ASSERT_EQ(all.scan.error, "");
  for (const std::size_t cut : {whole.size() / 3, whole.size() / 2, whole.size() - 30}) {
    write_bytes(path_, whole.substr(0, cut));
    // WHEN it is read
    const Read r = read_all(path_);
    // THEN the messages before the cut come back, each as written, and the error names
    // the file and the offset of the record the cut fell in
    EXPECT_GT(r.messages.size(), 0u) << cut;
    EXPECT_LT(r.messages.size(), cut < whole.size() - 100 ? all.messages.size() : all.messages.size() + 1) << cut;
    for (std::size_t i = 0; i < r.messages.size(); ++i) EXPECT_EQ(r.messages[i].data, all.messages[i].data);
    EXPECT_NE(r.scan.error.find(path_ + ": at byte "), std::string::npos) << r.scan.error;
    EXPECT_NE(r.scan.error.find("truncated"), std::string::npos) << r.scan.error;
  }
}

TEST_P(McapTest, AWriterThatNeverClosedLeavesEveryEndedChunk) {
  // GIVEN a writer that ended its chunks but was never closed (killed: no summary, no footer)
  {
    Writer w(path_, {"", "t", GetParam(), 1 << 20});
    const auto c = w.add_channel(w.add_schema("s", "jsonschema", "{}"), "t", "json");
    for (std::uint32_t i = 0; i < 10; ++i) w.write({c, i, i, i, "{}"});
    w.end_chunk();
    for (std::uint32_t i = 10; i < 15; ++i) w.write({c, i, i, i, "{}"});
    w.end_chunk();
    const std::string partial = bytes_of(path_);
    w.close();
    write_bytes(path_, partial);
  }
  // WHEN it is read, THEN all 15 messages of the two ended chunks are there, and it is
  // called truncated at the end of the file
  const Read r = read_all(path_);
  EXPECT_EQ(r.messages.size(), 15u);
  EXPECT_NE(r.scan.error.find("ends without a footer"), std::string::npos) << r.scan.error;
  EXPECT_NE(r.scan.error.find(": at byte " + std::to_string(fs::file_size(path_))), std::string::npos) << r.scan.error;
}

TEST_P(McapTest, AFlippedByteInAChunkIsCaughtAndNoneOfItsMessagesIsGiven) {
  write_sample(path_, 500, GetParam());
  std::string bytes = bytes_of(path_);
  const Read all = read_all(path_);
  // GIVEN one byte flipped in the middle of the third chunk
  const auto chunks = chunks_of(bytes);
  ASSERT_GT(chunks.size(), 3u);
  const std::size_t at = chunks[2].first + chunks[2].second / 2;
  bytes[at] = static_cast<char>(bytes[at] ^ 0x5A);
  write_bytes(path_, bytes);
  // WHEN it is read
  const Read r = read_all(path_);
  // THEN reading stops at the damaged record, with an error that names its offset, and every
  // message given is one that was written
  ASSERT_NE(r.scan.error, "");
  EXPECT_NE(r.scan.error.find(": at byte "), std::string::npos);
  const auto offset = std::stoull(r.scan.error.substr(r.scan.error.find(": at byte ") + 10));
  EXPECT_EQ(offset, chunks[2].first);
  EXPECT_LT(r.messages.size(), all.messages.size());
  EXPECT_EQ(r.scan.chunks, 2u);
  for (std::size_t i = 0; i < r.messages.size(); ++i) EXPECT_EQ(r.messages[i].data, all.messages[i].data);
}

TEST_P(McapTest, AMessageIndexThatDoesNotListItsChunksMessagesIsCaught) {
  write_sample(path_, 500, GetParam());
  const std::string whole = bytes_of(path_);
  const auto indexes = records_of(whole, '\x07');
  ASSERT_GT(indexes.size(), 4u);
  // GIVEN the third message index's first entry pointing one byte past its message (the
  // entry after the channel id and the array's length), or at another log time
  for (const std::size_t field : {9u + 2 + 4 + 8, 9u + 2 + 4}) {
    std::string bytes = whole;
    bump_u64(bytes, indexes[2] + field, 1);
    write_bytes(path_, bytes);
    // WHEN it is read, THEN the read stops there, naming the index and what differs
    const Read r = read_all(path_);
    EXPECT_NE(r.scan.error.find(": at byte " + std::to_string(indexes[2]) + ": message index of channel"),
              std::string::npos)
        << r.scan.error;
    EXPECT_NE(r.scan.error.find("first difference"), std::string::npos) << r.scan.error;
  }
}

TEST_P(McapTest, AChunkIndexThatNamesNoChunkOrAnotherSpanIsCaught) {
  write_sample(path_, 500, GetParam());
  const std::string whole = bytes_of(path_);
  const auto indexes = records_of(whole, '\x08');
  const auto chunks = chunks_of(whole);
  ASSERT_EQ(indexes.size(), chunks.size());
  // GIVEN the second chunk index's chunk offset (after the two times) off by one byte, its
  // start time, or its chunk length
  struct Case {
    std::size_t field;
    std::string says;
  };
  for (const Case& c : {Case{9 + 16, "chunk index: no chunk starts at byte " + std::to_string(chunks[1].first + 1)},
                        Case{9, "chunk index of the chunk at byte " + std::to_string(chunks[1].first) + ": message start time"},
                        Case{9 + 24, "chunk index of the chunk at byte " + std::to_string(chunks[1].first) + ": length"}}) {
    std::string bytes = whole;
    bump_u64(bytes, indexes[1] + c.field, 1);
    write_bytes(path_, bytes);
    // THEN every message is read (the data section is whole), and the index is named
    const Read r = read_all(path_);
    EXPECT_EQ(r.messages.size(), 1000u);
    EXPECT_NE(r.scan.error.find(": at byte " + std::to_string(indexes[1]) + ": " + c.says), std::string::npos)
        << r.scan.error;
  }
}

TEST_P(McapTest, ASummaryThatLeavesAChunkUnindexedIsCaught) {
  write_sample(path_, 500, GetParam());
  std::string bytes = bytes_of(path_);
  const auto indexes = records_of(bytes, '\x08');
  const auto chunks = chunks_of(bytes);
  ASSERT_GT(indexes.size(), 2u);
  // GIVEN the third chunk index turned into a private record (0x80: readers skip those),
  // and the footer's summary CRC zeroed (no CRC: the footer's own check is off)
  bytes[indexes[2]] = '\x80';
  const std::size_t footer = records_of(bytes, '\x02').at(0);
  for (std::size_t i = 0; i < 4; ++i) bytes[footer + 9 + 16 + i] = 0;
  write_bytes(path_, bytes);
  // THEN the footer names the chunk left out
  const Read r = read_all(path_);
  EXPECT_NE(r.scan.error.find("the chunk at byte " + std::to_string(chunks[2].first) + " has no chunk index"),
            std::string::npos)
      << r.scan.error;
}

INSTANTIATE_TEST_SUITE_P(Compression, McapTest, ::testing::Values("zstd", ""),
                         [](const auto& info) { return info.param.empty() ? std::string("none") : info.param; });

TEST(Mcap, TheSummaryCrcCoversTheSummary) {
  test::TempDir dir;
  const std::string path = dir.path() + "/r.mcap";
  write_sample(path, 20, "zstd");
  std::string bytes = bytes_of(path);
  // GIVEN a byte of the summary section (the channel topic in its copy there) changed
  const auto copy = bytes.rfind("/updraft/location");
  ASSERT_NE(copy, std::string::npos);
  ASSERT_GT(copy, bytes.find("/updraft/location"));
  bytes[copy + 1] = 'U';
  write_bytes(path, bytes);
  // THEN every message is still read, but the summary's CRC fails
  const Read r = read_all(path);
  EXPECT_EQ(r.messages.size(), 40u);
  EXPECT_NE(r.scan.error.find("summary CRC mismatch"), std::string::npos) << r.scan.error;
}

TEST(Mcap, TheDataSectionCrcCoversEveryByteBeforeIt) {
  test::TempDir dir;
  const std::string path = dir.path() + "/r.mcap";
  write_sample(path, 20, "zstd");
  std::string bytes = bytes_of(path);
  // GIVEN the header's library name altered (outside every chunk; only the data CRC sees it)
  const auto at = bytes.find("updraft-test");
  ASSERT_NE(at, std::string::npos);
  bytes[at] = 'U';
  write_bytes(path, bytes);
  const Read r = read_all(path);
  EXPECT_NE(r.scan.error.find("data section CRC mismatch"), std::string::npos) << r.scan.error;
}

TEST(Mcap, WhatIsNotMcapIsRefusedByName) {
  test::TempDir dir;
  const std::string path = dir.path() + "/not.mcap";
  write_bytes(path, "B,1,2,3\n");
  try {
    read(path, {});
    FAIL() << "read a file that is not MCAP";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": not an MCAP file"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read(dir.path() + "/missing.mcap", {}), InputError);
}

/// A file of hand-made records: magic, a header, then `records`.
std::string handmade(const std::string& records) {
  std::string b("\x89MCAP0\r\n", 8);
  b += std::string("\x01\x08\0\0\0\0\0\0\0", 9) + std::string(8, '\0');  // header: "" and ""
  return b + records;
}
std::string record(char op, const std::string& body) {
  std::string r(1, op);
  for (int i = 0; i < 8; ++i) r.push_back(static_cast<char>((body.size() >> (8 * i)) & 0xFF));
  return r + body;
}
std::string u16(int v) { return std::string{static_cast<char>(v & 0xFF), static_cast<char>(v >> 8)}; }
std::string str(const std::string& s) {
  std::string r;
  for (int i = 0; i < 4; ++i) r.push_back(static_cast<char>((s.size() >> (8 * i)) & 0xFF));
  return r + s;
}
std::string channel(int id, int schema, const std::string& topic) {
  return record('\x04', u16(id) + u16(schema) + str(topic) + str("json") + str(""));
}
std::string message(int channel_id) {
  return record('\x05', u16(channel_id) + std::string(4 + 8 + 8, '\0') + "{}");
}

TEST(Mcap, MalformedRecordsStopTheReadWhereTheyAre) {
  test::TempDir dir;
  const std::string path = dir.path() + "/bad.mcap";
  const std::string schema = record('\x03', u16(1) + str("s") + str("jsonschema") + str("{}"));
  const std::pair<std::string, std::string> cases[] = {
      {std::string(16, '\0'), "opcode 0x00"},                                          // zeros where records were
      {record('\x05', std::string(3, '\0')), "runs past the record's end"},            // a message too short
      {std::string("\x06\xff\xff\xff\xff\xff\xff\x00\x00", 9) + "x", "truncated"},  // a chunk of 2^56 bytes
      {channel(1, 7, "t"), "names schema 7"},
      {schema + channel(1, 1, "t") + message(2), "channel 2"},
      {schema + channel(1, 1, "t") + channel(1, 1, "u"), "channel 1 defined twice, differently"},
  };
  for (const auto& [records, why] : cases) {
    write_bytes(path, handmade(records));
    const Read r = read_all(path);
    EXPECT_THAT(r.scan.error, ::testing::HasSubstr(why)) << why;
    EXPECT_THAT(r.scan.error, ::testing::HasSubstr(path + ": at byte ")) << why;
    EXPECT_TRUE(r.messages.empty());
  }
  // A schema of id 0 is ignored (spec), a channel repeated the same is one channel, and its
  // messages are read; the file then ends without a footer.
  write_bytes(path, handmade(record('\x03', u16(0) + str("z") + str("") + str("")) + schema + channel(1, 1, "t") +
                             channel(1, 1, "t") + message(1) + message(1)));
  const Read r = read_all(path);
  EXPECT_EQ(r.schemas.size(), 1u);
  EXPECT_EQ(r.channels.size(), 1u);
  EXPECT_EQ(r.messages.size(), 2u);
  EXPECT_THAT(r.scan.error, ::testing::HasSubstr("without a footer"));
}

TEST(Mcap, TheBytesFollowTheSpecsLayout) {
  // The file's frame, byte for byte: magic, then a header record (opcode 1, uint64 length,
  // profile and library as uint32-prefixed strings); the same magic closes it, after a
  // footer of 20 bytes whose summary offset points at a schema record.
  test::TempDir dir;
  const std::string path = dir.path() + "/r.mcap";
  write_sample(path, 3, "");
  const std::string b = bytes_of(path);
  ASSERT_GT(b.size(), 64u);
  EXPECT_EQ(b.substr(0, 8), std::string("\x89MCAP0\r\n", 8));
  EXPECT_EQ(b.substr(b.size() - 8), std::string("\x89MCAP0\r\n", 8));
  EXPECT_EQ(b[8], '\x01');
  const std::string header_body = std::string("\0\0\0\0", 4) + std::string("\x0c\0\0\0", 4) + "updraft-test";
  EXPECT_EQ(b.substr(9, 8), std::string("\x14\0\0\0\0\0\0\0", 8));
  EXPECT_EQ(b.substr(17, header_body.size()), header_body);
  const std::size_t footer = b.size() - 8 - 29;
  EXPECT_EQ(b[footer], '\x02');
  EXPECT_EQ(b.substr(footer + 1, 8), std::string("\x14\0\0\0\0\0\0\0", 8));
  std::uint64_t summary_start = 0;
  for (int i = 7; i >= 0; --i) summary_start = (summary_start << 8) | static_cast<unsigned char>(b[footer + 9 + i]);
  ASSERT_LT(summary_start, footer);
  EXPECT_EQ(b[summary_start], '\x03');  // the summary's schemas
  EXPECT_EQ(b[summary_start - 13], '\x0f');  // data end: opcode, length 4, CRC
}

}  // namespace
}  // namespace updraft::mcap
