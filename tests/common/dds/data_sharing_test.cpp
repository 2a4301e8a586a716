// Data-sharing: bounded bulk types go through shared memory between participants of this
// host, a writer refuses a sample over the bound, and the segments a killed process leaves
// in /dev/shm are told apart from those still in use.
#include "dds/data_sharing.h"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <stdexcept>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "pipeline/service.h"
#include "pipeline/wire.h"
#include "support/subprocess.h"
#include "support/paths.h"

namespace {

namespace dds = updraft::dds;
namespace pipeline = updraft::pipeline;
namespace sweep = updraft::sweep;
namespace experiment = updraft::experiment;
namespace fs = std::filesystem;
using namespace std::chrono_literals;
using ::testing::HasSubstr;

constexpr int kSharingDomain = 188;
using updraft::test::kQuick;
const std::string kInstance = "0123456789abcdef01234567";
const char* kFlights = dds::Topic<sweep::FlightStateBatch>::kName;

/// A segment name as Fast DDS 2.9 gives one to an entity of a participant of process `pid`.
std::string segment_of(int pid, const char* entity = "0.0.3.3") {
  char name[96];
  std::snprintf(name, sizeof name, "fast_datasharing_01.0f.78.fd.%02x.%02x.01.0c.00.00.00.00_%s", pid & 0xff,
                (pid >> 8) & 0xff, entity);
  return name;
}

TEST(DataSharingSegments, ThePidComesFromTheNameFastDdsGivesASegment) {
  EXPECT_EQ(dds::data_sharing_segment_pid16("fast_datasharing_01.0f.78.fd.82.2a.01.0c.00.00.00.00_0.0.3.3"), 0x2a82);
  EXPECT_EQ(dds::data_sharing_segment_pid16(segment_of(70000)), 70000 % 65536);
  EXPECT_EQ(dds::data_sharing_segment_pid16("fastrtps_port7411"), std::nullopt);
  EXPECT_EQ(dds::data_sharing_segment_pid16("fast_datasharing_01.0f.78"), std::nullopt);
  EXPECT_EQ(dds::data_sharing_segment_pid16("fast_datasharing_01.0f.78.fd.8g.2a.01.0c.00.00.00.00_0.0.3.3"), std::nullopt);
  EXPECT_EQ(dds::data_sharing_segment_pid16("fast_datasharing_01-0f.78.fd.82.2a.01.0c.00.00.00.00_0.0.3.3"), std::nullopt);
}

TEST(DataSharingSegments, OnlyTheEndedProcesssSegmentsThatNobodyMapsAreRemoved) {
  // GIVEN two segments of an ended process 4242, one of them still mapped here (a reader
  // that has not dropped the dead writer yet), one of process 4243, and another file
  updraft::test::TempDir dir;
  const std::string mine = segment_of(4242, "0.0.3.3");
  const std::string mapped = segment_of(4242, "0.0.2.4");
  const std::string other = segment_of(4243);
  for (const auto& name : {mine, mapped, other, std::string("sem.fastrtps_port7411_mutex")}) {
    std::ofstream(dir.path() + "/" + name) << std::string(4096, 'x');
  }
  const int fd = open((dir.path() + "/" + mapped).c_str(), O_RDONLY);
  ASSERT_GE(fd, 0);
  void* map = mmap(nullptr, 4096, PROT_READ, MAP_SHARED, fd, 0);
  ASSERT_NE(map, MAP_FAILED);
  close(fd);
  EXPECT_EQ(dds::mapped_files(dir.path()).count(mapped), 1u);
  EXPECT_EQ(dds::mapped_files(dir.path()).count(mine), 0u);
  // WHEN 4242's segments are removed
  EXPECT_EQ(dds::remove_stale_data_sharing_segments(4242, dir.path()), std::vector<std::string>{mine});
  // THEN the mapped one and the other process's stay, until nobody maps it
  EXPECT_FALSE(fs::exists(dir.path() + "/" + mine));
  EXPECT_TRUE(fs::exists(dir.path() + "/" + mapped));
  EXPECT_TRUE(fs::exists(dir.path() + "/" + other));
  EXPECT_EQ(dds::data_sharing_segments_of(4242, dir.path()), std::vector<std::string>{mapped});
  munmap(map, 4096);
  EXPECT_EQ(dds::remove_stale_data_sharing_segments(4242, dir.path()), std::vector<std::string>{mapped});
  EXPECT_TRUE(dds::data_sharing_segments_of(4242, dir.path()).empty());
  EXPECT_TRUE(fs::exists(dir.path() + "/" + other));
  EXPECT_TRUE(fs::exists(dir.path() + "/sem.fastrtps_port7411_mutex"));
}

/// An order of `runs` runs of alpha 3 with the control sets of `controls`, flown.
sweep::FlightStateBatch flown_order(const experiment::SweepPlan& plan, unsigned runs, std::vector<std::uint32_t> controls) {
  sweep::AirBatch air;
  air.sweep_id(pipeline::sweep_id_of(plan));
  for (auto* id : {&air.route().farm(), &air.route().atmosphere(), &air.route().glider(), &air.route().worker()}) *id = kInstance;
  air.order_id(1);
  for (unsigned r = 0; r < runs; ++r) {
    sweep::RunRef ref;
    ref.alpha_index(3);
    ref.run_index(r);
    air.runs().push_back(ref);
  }
  air.control_alphas(std::move(controls));
  pipeline::fill_air(air, plan);
  sweep::FlightStateBatch b;
  b.sweep_id(air.sweep_id());
  b.route(air.route());
  b.order_id(air.order_id());
  b.runs(air.runs());
  b.control_alphas(air.control_alphas());
  pipeline::fill_flight(b, air, plan);
  return b;
}

TEST(BulkBounds, TheBoundsHoldTheLargestOrderAndLittleMore) {
  // GIVEN the quick preset (7 alphas, 8 runs each) and orders of up to 8 runs
  const experiment::SweepPlan plan({experiment::load_experiment(kQuick)});
  const auto bounds = pipeline::bulk_bounds(plan, 8, pipeline::sweep_id_of(plan));
  // WHEN the largest order is flown: 8 runs and the control set of every alpha
  const auto largest = flown_order(plan, 8, {0, 1, 2, 3, 4, 5, 6});
  const std::size_t bytes = dds::serialized_bytes(largest);
  // THEN it fits, with no more to spare than the longer ids and the slack
  EXPECT_LE(bytes, bounds.flight_bytes);
  EXPECT_LE(bounds.flight_bytes, bytes + 4 * (64 - kInstance.size()) + 64 + 8);
  // and the bound grows with the runs an order may carry
  const auto twice = pipeline::bulk_bounds(plan, 16, pipeline::sweep_id_of(plan));
  EXPECT_GT(twice.flight_bytes, bounds.flight_bytes + 7 * 8 * (8 * experiment::air_samples(plan.variant(0), experiment::DataSet::kTraining)));
  EXPECT_GT(twice.air_bytes, bounds.air_bytes);
  EXPECT_THROW(pipeline::bulk_bounds(plan, 0, "s"), std::invalid_argument);
}

/// What a reader received, for a test to wait on.
struct Received {
  std::mutex mutex;
  std::condition_variable cv;
  std::optional<sweep::FlightStateBatch> batch;
  void take(sweep::FlightStateBatch& b) {
    std::lock_guard lock(mutex);
    batch = std::move(b);
    cv.notify_all();
  }
  bool wait(std::chrono::seconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return batch.has_value(); });
  }
};

std::size_t own_segments() { return dds::data_sharing_segments_of(getpid()).size(); }

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

/// A writer and a reader of flight states in two participants of this process, bounded or not.
void deliver(bool bounded, std::size_t& segments_while_matched, Received& got) {
  const std::string profiles = dds::resolve_profiles_file("");
  const experiment::SweepPlan plan({experiment::load_experiment(kQuick)});
  const auto bounds = pipeline::bulk_bounds(plan, 8, pipeline::sweep_id_of(plan));
  dds::Participant glider(kSharingDomain, profiles, "glider");
  dds::Participant worker(kSharingDomain, profiles, "worker");
  if (bounded) {
    glider.bound_type(kFlights, bounds.flight_bytes);
    worker.bound_type(kFlights, bounds.flight_bytes);
  }
  dds::Reader<sweep::FlightStateBatch> reader(
      worker, [&](sweep::FlightStateBatch& b, const auto&) { got.take(b); }, {"worker.x"});
  dds::Writer<sweep::FlightStateBatch> writer(glider, {"worker.x"});
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  ASSERT_TRUE(reader.wait_for_writers(1, 20s));
  segments_while_matched = own_segments();
  const auto sent = flown_order(plan, 8, {0, 1, 2, 3, 4, 5, 6});
  ASSERT_TRUE(writer.write(sent));
  ASSERT_TRUE(got.wait(20s));
  EXPECT_TRUE(same_bits(got.batch->airspeed_m_s(), sent.airspeed_m_s()));
  EXPECT_TRUE(same_bits(got.batch->teacher_vertical_air_m_s(), sent.teacher_vertical_air_m_s()));
  EXPECT_EQ(got.batch->runs().size(), 8u);
}

TEST(DataSharing, ABoundedBulkTypeGoesThroughSharedMemoryAndAnUnboundedOneDoesNot) {
  ASSERT_EQ(own_segments(), 0u);
  // GIVEN a glider's flight-state writer and a worker's reader on this host
  // WHEN both bound the type
  std::size_t shared = 0;
  Received by_sharing;
  deliver(true, shared, by_sharing);
  // THEN the writer's pool and the reader's notification are segments in /dev/shm, and the
  // batch arrives bit for bit; deleted, they leave nothing
  EXPECT_EQ(shared, 2u);
  EXPECT_EQ(own_segments(), 0u);
  // WHEN neither does (UDP): no segment, the same batch
  std::size_t unshared = 0;
  Received by_udp;
  deliver(false, unshared, by_udp);
  EXPECT_EQ(unshared, 0u);
  ASSERT_TRUE(by_sharing.batch && by_udp.batch);
  EXPECT_TRUE(same_bits(by_sharing.batch->flight_path_angle_rad(), by_udp.batch->flight_path_angle_rad()));
}

TEST(DataSharing, AWriterRefusesASampleOverItsBoundAndABoundComesBeforeTheTopic) {
  const experiment::SweepPlan plan({experiment::load_experiment(kQuick)});
  dds::Participant p(kSharingDomain + 1, dds::resolve_profiles_file(""), "glider");
  const auto sample = flown_order(plan, 2, {});
  p.bound_type(kFlights, static_cast<std::uint32_t>(dds::serialized_bytes(sample) - 1));
  dds::Writer<sweep::FlightStateBatch> writer(p, {"worker.x"});
  try {
    writer.write(sample);
    ADD_FAILURE() << "a sample over the bound was written";
  } catch (const std::length_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("updraft/flight_states sample of " + std::to_string(dds::serialized_bytes(sample)) +
                                    " bytes is over its type's bound"));
  }
  EXPECT_TRUE(writer.write(flown_order(plan, 1, {})));
  EXPECT_THROW(p.bound_type(kFlights, 1 << 20), std::logic_error);
}

}  // namespace
