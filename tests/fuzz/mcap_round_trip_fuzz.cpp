// libFuzzer: the MCAP writer, then the reader, on recordings made from the input (up to
// three channels, messages at any log times in any order, payloads of any bytes, chunks of
// any size, zstd or none). Properties: the reader finds the file whole (every CRC and index
// checks out), gives back every message as written and in order, and the summary's
// statistics as the writer counted them.
#include <fuzzer/FuzzedDataProvider.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "mcap/mcap.h"

namespace {

namespace mcap = updraft::mcap;

[[noreturn]] void broken(const std::string& what) {
  std::fprintf(stderr, "mcap_round_trip_fuzz: property broken: %s\n", what.c_str());
  std::abort();
}

bool same(const mcap::Message& a, const mcap::Message& b) {
  return a.channel_id == b.channel_id && a.sequence == b.sequence && a.log_time_ns == b.log_time_ns &&
         a.publish_time_ns == b.publish_time_ns && a.data == b.data;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = "/tmp/mcap_round_trip_fuzz." + std::to_string(getpid()) + ".mcap";
  FuzzedDataProvider in(data, size);
  mcap::WriterOptions options;
  options.compression = in.ConsumeBool() ? "zstd" : "";
  options.chunk_bytes = in.ConsumeIntegralInRange<std::size_t>(1, 8192);
  std::vector<mcap::Message> written;
  mcap::Statistics counted;
  {
    mcap::Writer w(path, options);
    const auto schema = w.add_schema("updraft::msg::ThermalDetection", "omgidl", "module updraft { };");
    const int channels = in.ConsumeIntegralInRange(1, 3);
    for (int c = 0; c < channels; ++c) w.add_channel(schema, "topic/" + std::to_string(c), "cdr");
    while (in.remaining_bytes() > 0 && written.size() < 2000) {
      mcap::Message m;
      m.channel_id = static_cast<std::uint16_t>(in.ConsumeIntegralInRange(1, channels));
      m.sequence = in.ConsumeIntegral<std::uint32_t>();
      m.log_time_ns = in.ConsumeIntegral<std::uint64_t>();
      m.publish_time_ns = in.ConsumeIntegral<std::uint64_t>();
      m.data = in.ConsumeRandomLengthString(512);
      if (in.ConsumeIntegralInRange(0, 15) == 0) w.end_chunk();
      w.write(m);
      written.push_back(std::move(m));
    }
    w.close();
    counted = w.statistics();
  }
  std::vector<mcap::Message> read;
  const mcap::Scan scan = mcap::read(path, {nullptr, nullptr, [&](const mcap::Message& m) { read.push_back(m); }});
  std::remove(path.c_str());
  if (!scan.error.empty()) broken("the reader refuses what the writer wrote: " + scan.error);
  if (!scan.has_summary || !scan.statistics) broken("no summary read back");
  if (read.size() != written.size()) broken("messages lost or added");
  for (std::size_t i = 0; i < read.size(); ++i)
    if (!same(read[i], written[i])) broken("message " + std::to_string(i) + " differs");
  const mcap::Statistics& s = *scan.statistics;
  if (s.message_count != counted.message_count || s.chunk_count != counted.chunk_count ||
      s.chunk_count != scan.chunks || s.channel_message_counts != counted.channel_message_counts ||
      s.message_start_time_ns != counted.message_start_time_ns || s.message_end_time_ns != counted.message_end_time_ns)
    broken("the statistics read back differ from the writer's");
  return 0;
}
