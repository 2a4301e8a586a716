// A routed writer (one per receiving process, into that process's partition) lives while its
// receiver reads; a reader of every partition, as `updraft echo` of a routed topic is, keeps
// none of them alive.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>

#include "dds/participant.h"
#include "dds/pubsub.h"
#include "dds/topics.h"

namespace {

namespace dds = updraft::dds;
namespace sweep = updraft::sweep;
using namespace std::chrono_literals;

constexpr int kRoutedDomain = 187;
constexpr int kLatchDomain = 199;

/// The order ids a reader received.
struct Orders {
  std::mutex mutex;
  std::condition_variable cv;
  std::set<std::uint64_t> ids;
  void add(const sweep::RunResults& r) {
    std::lock_guard lock(mutex);
    ids.insert(r.order_id());
    cv.notify_all();
  }
  bool wait_for(std::uint64_t id, std::chrono::seconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return ids.count(id) > 0; });
  }
};

sweep::RunResults results_of_order(std::uint64_t id) {
  sweep::RunResults r;
  r.order_id(id);
  return r;
}

/// Calls release_unmatched(`unmatched_for`) until it frees something or `timeout` passes
/// (a receiver's leaving reaches the writer as an event of Fast DDS's own thread).
std::size_t released_within(dds::RoutedWriter<sweep::RunResults>& routed, std::chrono::milliseconds unmatched_for,
                            std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (const std::size_t freed = routed.release_unmatched(unmatched_for); freed > 0) return freed;
    if (std::chrono::steady_clock::now() > deadline) return 0;
    std::this_thread::sleep_for(20ms);
  }
}

TEST(RoutedWriter, IsFreedWhenItsReceiverLeavesThoughAReaderOfEveryPartitionStillMatchesIt) {
  // GIVEN a sender of results routed to farms, and an onlooker that reads every partition
  const std::string profiles = dds::resolve_profiles_file("");
  dds::Participant sender(kRoutedDomain, profiles, "sender");
  dds::Participant onlooker(kRoutedDomain, profiles, "onlooker");
  Orders seen;
  dds::Reader<sweep::RunResults> everything(onlooker, [&](sweep::RunResults& r, const auto&) { seen.add(r); }, {"*"});
  dds::RoutedWriter<sweep::RunResults> routed(sender, "farm");
  {
    // ... and a farm that reads its own partition, which gets a sample routed to it
    dds::Participant farm(kRoutedDomain, profiles, "farm");
    Orders got;
    dds::Reader<sweep::RunResults> reader(farm, [&](sweep::RunResults& r, const auto&) { got.add(r); },
                                          {dds::partition_of("farm", farm.instance())});
    ASSERT_TRUE(routed.write(farm.instance(), results_of_order(1)));
    ASSERT_TRUE(got.wait_for(1, 20s));
    ASSERT_TRUE(seen.wait_for(1, 20s));
    {
      // ... and that reads it with a second reader too, which goes first
      Orders also;
      dds::Reader<sweep::RunResults> second(farm, [&](sweep::RunResults& r, const auto&) { also.add(r); },
                                            {dds::partition_of("farm", farm.instance())});
      ASSERT_TRUE(also.wait_for(1, 20s));  // (the writer's history, as a late reader gets it)
    }
    // while the farm reads, its writer stays
    EXPECT_EQ(routed.release_unmatched(), 0u);
    EXPECT_EQ(routed.size(), 1u);
    ASSERT_TRUE(routed.write(farm.instance(), results_of_order(3)));
    ASSERT_TRUE(got.wait_for(3, 20s));
    EXPECT_EQ(routed.release_unmatched(), 0u);
    // WHEN the farm leaves (its reader and participant deleted)
  }
  // THEN its writer is freed, though the onlooker's reader still matches it (it was kept, one
  // for each farm a worker ever served, as long as an `updraft echo run_results` ran)
  EXPECT_EQ(released_within(routed, 60s, 20s), 1u);
  EXPECT_EQ(routed.size(), 0u);

  // GIVEN a farm that matches, reads and leaves between two looks of the sender
  {
    dds::Participant farm(kRoutedDomain, profiles, "farm");
    Orders got;
    dds::Reader<sweep::RunResults> reader(farm, [&](sweep::RunResults& r, const auto&) { got.add(r); },
                                          {dds::partition_of("farm", farm.instance())});
    ASSERT_TRUE(routed.write(farm.instance(), results_of_order(4)));
    ASSERT_TRUE(got.wait_for(4, 20s));
  }
  // THEN its writer is freed at the next look, not after the 60 s a receiver has to match:
  // its receiver's match was latched as it happened
  EXPECT_EQ(released_within(routed, 60s, 20s), 1u);
  EXPECT_EQ(routed.size(), 0u);

  // GIVEN a sample routed to a process that never reads, seen by the onlooker alone
  ASSERT_TRUE(routed.write("fedcba9876543210fedcba98", results_of_order(2)));
  ASSERT_TRUE(seen.wait_for(2, 20s));
  // THEN its writer is kept for the while a receiver has to match, and freed after it
  EXPECT_EQ(routed.release_unmatched(60s), 0u);
  EXPECT_EQ(released_within(routed, 0ms, 20s), 1u);
  EXPECT_EQ(routed.size(), 0u);
}

TEST(RoutedWriter, AWriterLatchesTheMatchOfItsReceiverAloneAndOthersLatchNone) {
  // A writer keeps no record of the processes it met but its receiver's: a long-lived writer
  // (presence, progress) that latched every reader's process kept one entry for each farm a
  // worker ever met (about 450 bytes a farm, in the soak's creep).
  const std::string profiles = dds::resolve_profiles_file("");
  dds::Participant sender(kLatchDomain, profiles, "sender");
  const auto partition = std::vector<std::string>{"p"};
  dds::Writer<sweep::RunResults> plain(sender, partition);
  dds::Writer<sweep::RunResults> for_someone_else(sender, partition, dds::Topic<sweep::RunResults>::kProfile, std::nullopt,
                                                  std::string("fedcba9876543210fedcba98"));
  std::optional<dds::Writer<sweep::RunResults>> for_the_farm;
  {
    dds::Participant farm(kLatchDomain, profiles, "farm");
    for_the_farm.emplace(sender, partition, dds::Topic<sweep::RunResults>::kProfile, std::nullopt, farm.instance());
    Orders got;
    dds::Reader<sweep::RunResults> reader(farm, [&](sweep::RunResults& r, const auto&) { got.add(r); }, partition);
    ASSERT_TRUE(for_the_farm->write(results_of_order(1)));
    ASSERT_TRUE(got.wait_for(1, 20s));
    ASSERT_TRUE(plain.wait_for_readers(1, 20s));
    ASSERT_TRUE(for_someone_else.wait_for_readers(1, 20s));
    EXPECT_TRUE(for_the_farm->matched_with(farm.instance()));
    EXPECT_TRUE(plain.matched_with(farm.instance()));  // every writer knows who is matched now
    EXPECT_TRUE(for_the_farm->ever_matched_receiver());
    EXPECT_FALSE(plain.ever_matched_receiver());
    EXPECT_FALSE(for_someone_else.ever_matched_receiver());
  }
  // After the farm has gone, its writer still says it matched once; the others said nothing.
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (for_the_farm->matched() > 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
  EXPECT_EQ(for_the_farm->matched(), 0);
  EXPECT_TRUE(for_the_farm->ever_matched_receiver());
  EXPECT_FALSE(plain.ever_matched_receiver());
}

}  // namespace
