// The bytes a sample came in as: the catalogue's raw reader (recorder, bridge, echo) hands on
// a foreign writer's payload byte for byte, the raw writer (player) sends the bytes it is
// given, and a payload that no generated code can read is refused without harm.
#include "dds/catalogue.h"
#include "dds/pubsub.h"
#include "support/cdr.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <vector>

namespace {

using namespace std::chrono_literals;
using updraft::dds::Participant;

// A domain of its own for each test: ctest runs tests side by side, and two on one domain
// would read each other's detections.
constexpr int kRawReaderDomain = 189, kRawWriterDomain = 190, kXcdr2Domain = 191, kHistoryDomain = 192,
              kParameterListDomain = 194, kBoundDomain = 197, kKindsDomain = 198;

updraft::msg::ThermalDetection detection(const std::string& aircraft, std::uint64_t time_us) {
  updraft::msg::ThermalDetection d;
  d.aircraft_id(aircraft);
  d.time_us(time_us);
  d.measured_time_us(time_us - 100000);
  d.verdict(1);
  d.output(0.625);
  d.confidence(0.625);
  d.model_id("netto");
  return d;
}

std::string big_endian(const updraft::msg::ThermalDetection& d) { return updraft::test::big_endian_cdr(d); }
using updraft::test::hex;

struct Received {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<updraft::dds::RawSample> samples;
  void add(const updraft::dds::RawSample& s) {
    std::lock_guard lock(mutex);
    samples.push_back(s);
    cv.notify_all();
  }
  bool wait_for(std::size_t n, std::chrono::seconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return samples.size() >= n; });
  }
};

/// A writer's participant and a reader's, on one domain.
struct Sides {
  explicit Sides(int domain)
      : writer(domain, updraft::dds::resolve_profiles_file(""), "wire-writer"),
        reader(domain, updraft::dds::resolve_profiles_file(""), "wire-reader") {}
  Participant writer, reader;
};

TEST(WireBytes, TheRawReaderHandsOnAForeignWritersBytesAsTheyCameNotReencoded) {
  Sides sides(kRawReaderDomain);
  // GIVEN a writer that sends a detection big-endian, as another host or vendor may
  const auto sent = detection("BE-1", 7000000);
  const std::string be = big_endian(sent);
  ASSERT_EQ(be[1], 0) << "not a CDR_BE encapsulation: " << hex(be);
  ASSERT_NE(be, updraft::dds::encode_cdr(sent)) << "this host's own encoding must differ, or the test shows nothing";
  updraft::dds::Writer<updraft::msg::ThermalDetection> writer(sides.writer);
  // WHEN the catalogue's raw reader (what the recorder and the bridge read with) takes it
  Received got;
  updraft::dds::RawReader reader(sides.reader, updraft::dds::catalogue_topic("detections"),
                                 [&](const updraft::dds::RawSample& s) { got.add(s); });
  ASSERT_TRUE(writer.wait_for_readers(1, 30s));
  {
    updraft::dds::GivenPayload given(be);
    ASSERT_TRUE(writer.write(sent));
  }
  ASSERT_TRUE(got.wait_for(1, 30s));
  // THEN it hands on exactly the bytes sent, which still decode into the sample
  std::lock_guard lock(got.mutex);
  EXPECT_EQ(hex(got.samples[0].cdr), hex(be));
  updraft::msg::ThermalDetection decoded;
  ASSERT_TRUE(updraft::dds::decode_cdr(got.samples[0].cdr, decoded));
  EXPECT_EQ(decoded.aircraft_id(), "BE-1");
  EXPECT_EQ(decoded.time_us(), 7000000u);
  EXPECT_EQ(decoded.output(), 0.625);
}

TEST(WireBytes, TheRawWriterSendsTheBytesItIsGivenAndRefusesWhatIsNoSample) {
  Sides sides(kRawWriterDomain);
  // GIVEN the catalogue's raw writer (what `updraft play` writes with) and a raw reader
  updraft::dds::RawWriter writer(sides.writer, updraft::dds::catalogue_topic("detections"));
  Received got;
  updraft::dds::RawReader reader(sides.reader, updraft::dds::catalogue_topic("detections"),
                                 [&](const updraft::dds::RawSample& s) { got.add(s); });
  ASSERT_TRUE(writer.wait_for_readers(1, 30s));
  // WHEN it is given a big-endian detection, a cut one, and then a little-endian one with 4
  // bytes after its last field (longer than this library would encode it, and still a sample)
  const std::string be = big_endian(detection("BE-2", 8000000));
  const std::string le = updraft::dds::encode_cdr(detection("LE-2", 9000000)) + std::string(4, '\0');
  EXPECT_TRUE(writer.write(be, 1700000000123456789ull));
  EXPECT_FALSE(writer.write(be.substr(0, be.size() / 2), 1700000000123456790ull));
  EXPECT_TRUE(writer.write(le, 1700000000123456791ull));
  // THEN the two samples arrive as given, stamped as given, and the cut one never does
  ASSERT_TRUE(got.wait_for(2, 30s));
  ASSERT_TRUE(writer.wait_for_acknowledgments(10s));
  std::lock_guard lock(got.mutex);
  ASSERT_EQ(got.samples.size(), 2u);
  EXPECT_EQ(hex(got.samples[0].cdr), hex(be));
  EXPECT_EQ(got.samples[0].source_time_ns, 1700000000123456789ull);
  EXPECT_EQ(hex(got.samples[1].cdr), hex(le));
  EXPECT_EQ(got.samples[1].source_time_ns, 1700000000123456791ull);
}

TEST(WireBytes, APayloadOfAnEncapsulationNoGeneratedCodeReadsIsRefusedAndTheReaderGoesOn) {
  Sides sides(kXcdr2Domain);
  // GIVEN a foreign writer whose first payload says XCDR2 (encapsulation 0x0007, which Fast
  // CDR 1 throws on) and whose second is an ordinary sample
  const auto good = detection("GOOD", 2000000);
  std::string xcdr2 = updraft::dds::encode_cdr(detection("XCDR2", 1000000));
  xcdr2[1] = 0x07;
  updraft::dds::Writer<updraft::msg::ThermalDetection> writer(sides.writer);
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::string> aircraft;
  std::vector<std::string> bytes;
  std::string wire;
  updraft::dds::Reader<updraft::msg::ThermalDetection> reader(
      sides.reader,
      [&](const updraft::msg::ThermalDetection& d, const eprosima::fastdds::dds::SampleInfo&) {
        std::lock_guard lock(mutex);
        aircraft.push_back(d.aircraft_id());
        bytes.push_back(wire);
        cv.notify_all();
      },
      {}, {}, updraft::dds::Topic<updraft::msg::ThermalDetection>::kProfile, std::nullopt, &wire);
  ASSERT_TRUE(writer.wait_for_readers(1, 30s));
  // WHEN both are written, in this order, reliably
  {
    updraft::dds::GivenPayload given(xcdr2);
    ASSERT_TRUE(writer.write(detection("XCDR2", 1000000)));
  }
  ASSERT_TRUE(writer.write(good));
  ASSERT_TRUE(writer.wait_for_acknowledgments(10s));
  // THEN the reader, its process still alive, took only the ordinary one, with its bytes
  std::unique_lock lock(mutex);
  ASSERT_TRUE(cv.wait_for(lock, 30s, [&] { return !aircraft.empty(); }));
  EXPECT_EQ(aircraft, std::vector<std::string>{"GOOD"});
  ASSERT_EQ(bytes.size(), 1u);
  EXPECT_EQ(hex(bytes[0]), hex(updraft::dds::encode_cdr(good)));
}

TEST(WireBytes, AHistoryDeliveredAtOnceKeepsEachSamplesOwnBytes) {
  Sides sides(kHistoryDomain);
  // GIVEN five big-endian detections written before any reader (the topic is TRANSIENT_LOCAL)
  updraft::dds::Writer<updraft::msg::ThermalDetection> writer(sides.writer);
  std::vector<std::string> sent;
  for (std::uint64_t i = 1; i <= 5; ++i) {
    const auto d = detection("HISTORY-" + std::to_string(i), i * 1000000);
    sent.push_back(big_endian(d));
    updraft::dds::GivenPayload given(sent.back());
    ASSERT_TRUE(writer.write(d));
  }
  // WHEN a raw reader joins and takes the history
  Received got;
  updraft::dds::RawReader reader(sides.reader, updraft::dds::catalogue_topic("detections"),
                                 [&](const updraft::dds::RawSample& s) { got.add(s); });
  // THEN each sample comes with its own bytes, in order
  ASSERT_TRUE(got.wait_for(5, 30s));
  std::lock_guard lock(got.mutex);
  ASSERT_EQ(got.samples.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(hex(got.samples[i].cdr), hex(sent[i])) << "sample " << i;
}

TEST(WireBytes, AParameterListPayloadIsRefusedRatherThanReadAsPlainCdr) {
  Sides sides(kParameterListDomain);
  // GIVEN a foreign writer whose first payload says PL_CDR_LE (0x0003: a parameter list,
  // which Fast CDR 1 would read as plain CDR, into garbage that decodes)
  const auto good = detection("GOOD", 2000000);
  std::string pl = updraft::dds::encode_cdr(detection("PL", 1000000));
  pl[1] = 0x03;
  updraft::dds::Writer<updraft::msg::ThermalDetection> writer(sides.writer);
  Received got;
  updraft::dds::RawReader reader(sides.reader, updraft::dds::catalogue_topic("detections"),
                                 [&](const updraft::dds::RawSample& s) { got.add(s); });
  ASSERT_TRUE(writer.wait_for_readers(1, 30s));
  {
    updraft::dds::GivenPayload given(pl);
    ASSERT_TRUE(writer.write(detection("PL", 1000000)));
  }
  ASSERT_TRUE(writer.write(good));
  ASSERT_TRUE(writer.wait_for_acknowledgments(10s));
  // THEN only the plain one is handed on, and the catalogue's decoder refuses the other too
  ASSERT_TRUE(got.wait_for(1, 30s));
  std::lock_guard lock(got.mutex);
  ASSERT_EQ(got.samples.size(), 1u);
  EXPECT_EQ(hex(got.samples[0].cdr), hex(updraft::dds::encode_cdr(good)));
  updraft::msg::ThermalDetection d;
  EXPECT_FALSE(updraft::dds::decode_cdr(pl, d));
}

TEST(WireBytesBound, GivenBytesOverTheTypesBoundAreNotWritten) {
  // GIVEN a participant that bounds detections at 64 bytes (as data-sharing bounds a type)
  Participant p(kBoundDomain, updraft::dds::resolve_profiles_file(""), "wire-bound");
  p.bound_type(updraft::dds::Topic<updraft::msg::ThermalDetection>::kName, 64);
  updraft::dds::Writer<updraft::msg::ThermalDetection> writer(p);
  // WHEN it is given 96 bytes to send
  const auto d = detection("B", 1);
  const std::string long_bytes = updraft::dds::encode_cdr(d) + std::string(96 - updraft::dds::encode_cdr(d).size(), '\0');
  updraft::dds::GivenPayload given(long_bytes);
  // THEN the write fails rather than run past the payload
  EXPECT_FALSE(writer.write(d));
}

TEST(WireBytesTopics, ATopicMadeWithOneKindOfTypeIsNotHandedToAnother) {
  // GIVEN a participant whose detections topic a typed reader made
  Participant p(kKindsDomain, updraft::dds::resolve_profiles_file(""), "wire-kinds");
  updraft::dds::Reader<updraft::msg::ThermalDetection> typed(
      p, [](const updraft::msg::ThermalDetection&, const eprosima::fastdds::dds::SampleInfo&) {});
  // WHEN a reader of the same topic with the plain generated type (another class) is made
  // THEN it is refused in one line naming the topic
  try {
    p.topic(updraft::dds::Topic<updraft::msg::ThermalDetection>::kName, new updraft::msg::ThermalDetectionPubSubType());
    FAIL() << "no error";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("topic updraft/detections is made in this participant"), std::string::npos)
        << e.what();
  }
}

}  // namespace

TEST(WireBytesType, GivenBytesSizeAndFillTheOneWriteTheyAreGivenForAndNoOther) {
  // No DDS: the wrapped type as a writer calls it, for a payload of another size than this
  // host would write (a big-endian writer's, with a longer model id).
  updraft::dds::GeneratedType<updraft::dds::Topic<updraft::msg::ThermalDetection>::PubSubType> type;
  auto sample = detection("g1", 1000000);
  const std::uint32_t own = type.getSerializedSizeProvider(&sample)();
  auto longer = detection("g1", 1000000);
  longer.model_id("learned(mlp m-0123456789abcdef, rising above 0.30 until below 0.30)");
  const std::string given = big_endian(longer);
  ASSERT_GT(given.size(), own);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(given.size()) + 64);
  {
    updraft::dds::GivenPayload bytes(given);
    EXPECT_EQ(type.getSerializedSizeProvider(&sample)(), given.size()) << "Fast DDS sizes the write by the given bytes";
    ASSERT_TRUE(type.serialize(&sample, &payload));
    EXPECT_EQ(hex(std::string(reinterpret_cast<const char*>(payload.data), payload.length)), hex(given));
    EXPECT_EQ(payload.encapsulation, CDR_BE);
    // Taken by that write: the next one is the sample's own.
    ASSERT_TRUE(type.serialize(&sample, &payload));
    EXPECT_EQ(payload.length, own);
    EXPECT_EQ(payload.encapsulation, CDR_LE);
  }
  EXPECT_EQ(type.getSerializedSizeProvider(&sample)(), own) << "given bytes last one scope";
  // Bytes that do not fit the payload Fast DDS made are not written in part.
  eprosima::fastrtps::rtps::SerializedPayload_t small(static_cast<std::uint32_t>(given.size()) - 1);
  updraft::dds::GivenPayload bytes(given);
  EXPECT_FALSE(type.serialize(&sample, &small));
  EXPECT_EQ(small.length, 0u);
}
