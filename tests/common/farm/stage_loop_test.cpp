// A stage's loop without a process: admitted orders in, the next ready one out, a lost
// farm's orders dropped.
#include "farm/stage_loop.h"

#include <gtest/gtest.h>

#include <chrono>

using namespace updraft::farm;
using namespace std::chrono_literals;
using updraft::experiment::RunKey;

namespace {

using WorkerLoop = StageLoop<WorkerBook>;

/// An order of `farm` with one run of alpha 0 and alpha 0's control set: ready at once.
OrderData farm_order(const Instance& farm, std::uint64_t id) {
  OrderData o;
  o.farm = farm;
  o.order_id = id;
  o.runs = {RunKey{0, static_cast<std::uint32_t>(id)}};
  auto buffers = std::make_shared<OrderBuffers>();
  buffers->states.resize(3);
  o.control.emplace_back(0, buffers->states.view().rows(0, 3));
  o.buffers = std::move(buffers);
  return o;
}

Member peer(Role role, const Instance& instance) { return Member{role, instance, instance, "host", 1, 1}; }

std::vector<std::pair<Instance, std::uint64_t>> drain(WorkerLoop& loop) {
  std::vector<std::pair<Instance, std::uint64_t>> out;
  while (auto o = loop.next()) out.emplace_back(o->farm, o->order_id);
  return out;
}

using Orders = std::vector<std::pair<Instance, std::uint64_t>>;

}  // namespace

TEST(StageLoop, AnOrderThatComesTwiceIsHeldOnceAndCountedAsADuplicate) {
  WorkerLoop loop;
  EXPECT_EQ(loop.admit(farm_order("f1", 1)), Intake::kQueued);
  EXPECT_EQ(loop.admit(farm_order("f1", 1)), Intake::kDuplicate);
  EXPECT_EQ(loop.admit(farm_order("f2", 1)), Intake::kQueued) << "another farm's order 1 is another order";
  EXPECT_EQ(loop.admitted(), 3u);
  EXPECT_EQ(loop.duplicates(), 1u);
  EXPECT_EQ(drain(loop), (Orders{{"f1", 1}, {"f2", 1}}));
}

TEST(StageLoop, AFarmLostTakesItsQueuedOrdersWithItAndNoOtherFarms) {
  const Time t0{};
  WorkerLoop loop;
  loop.seen(peer(Role::kFarm, "f1"), t0);
  loop.seen(peer(Role::kFarm, "f2"), t0);
  loop.admit(farm_order("f1", 1));
  loop.admit(farm_order("f2", 1));
  loop.admit(farm_order("f1", 2));
  // WHEN f1's liveliness is lost
  const auto dropped = loop.lost("f1", t0 + 1s);
  // THEN its two orders are gone, f2's is still next, and a second loss report drops nothing
  ASSERT_TRUE(dropped);
  EXPECT_EQ(*dropped, 2u);
  EXPECT_FALSE(loop.lost("f1", t0 + 2s)) << "already lost";
  EXPECT_EQ(drain(loop), (Orders{{"f2", 1}}));
  // AND an order f1 sends after it is back is taken again
  loop.seen(peer(Role::kFarm, "f1"), t0 + 3s);
  loop.admit(farm_order("f1", 3));
  EXPECT_EQ(drain(loop), (Orders{{"f1", 3}}));
}

TEST(StageLoop, ALostPeerThatIsNoFarmDropsNothingButIsLost) {
  const Time t0{};
  WorkerLoop loop;
  loop.seen(peer(Role::kGlider, "g1"), t0);
  loop.admit(farm_order("g1", 1));  // an order whose farm field names the glider: kept
  EXPECT_FALSE(loop.lost("g1", t0 + 1s));
  EXPECT_FALSE(loop.peers().is_alive("g1")) << "the glider is lost all the same";
  EXPECT_FALSE(loop.lost("stranger", t0 + 1s)) << "nobody's, holding nothing";
  EXPECT_EQ(drain(loop), (Orders{{"g1", 1}}));
}

TEST(StageLoop, AFarmLostWithNothingQueuedDropsNoneAndOneBackByLivelinessIsLostAgain) {
  const Time t0{};
  WorkerLoop loop;
  loop.seen(peer(Role::kFarm, "f1"), t0);
  EXPECT_EQ(loop.lost("f1", t0 + 1s), std::optional<std::size_t>(0));
  loop.alive("f1", t0 + 2s);
  EXPECT_TRUE(loop.peers().is_alive("f1"));
  loop.admit(farm_order("f1", 1));
  EXPECT_EQ(loop.lost("f1", t0 + 3s), std::optional<std::size_t>(1));
  EXPECT_FALSE(loop.next());
}

TEST(StageLoop, AFarmTheBookForgotThatIsLostWithOrdersHeldHasThemDropped) {
  // GIVEN a farm forgotten long after a loss, whose orders came in again before its next
  // presence sample (its liveliness alone came back)
  const Time t0{};
  WorkerLoop loop;
  loop.seen(peer(Role::kFarm, "f1"), t0);
  loop.lost("f1", t0 + 1s);
  loop.tick(t0 + 1s + 11min);
  ASSERT_EQ(loop.peers().find("f1"), nullptr);
  loop.alive("f1", t0 + 12min);
  loop.admit(farm_order("f1", 7));
  // WHEN it is lost again, THEN its order leaves the book all the same
  EXPECT_EQ(loop.lost("f1", t0 + 13min), std::optional<std::size_t>(1));
  EXPECT_FALSE(loop.next());
}

TEST(StageLoop, PeersLostTenMinutesAgoAreForgottenAtATick) {
  const Time t0{};
  WorkerLoop loop;
  loop.seen(peer(Role::kFarm, "f1"), t0);
  loop.seen(peer(Role::kFarm, "f2"), t0);
  loop.lost("f1", t0 + 1s);
  loop.tick(t0 + 1s + 9min + 59s);
  EXPECT_EQ(loop.peers().size(), 2u) << "lost, but not long enough ago";
  loop.tick(t0 + 2s + 10min);
  EXPECT_EQ(loop.peers().size(), 1u);
  EXPECT_EQ(loop.peers().find("f1"), nullptr);
  EXPECT_NE(loop.peers().find("f2"), nullptr) << "alive: kept";
}

TEST(StageLoop, EachSabotageDoesWhatItSaysSoThatTheSimulatorCanShowItCaught) {
  const Time t0{};
  WorkerLoop keeps;
  keeps.sabotage_for_tests(StageSabotage::kKeepLostFarmsOrders);
  keeps.seen(peer(Role::kFarm, "f1"), t0);
  keeps.admit(farm_order("f1", 1));
  EXPECT_EQ(keeps.lost("f1", t0 + 1s), std::optional<std::size_t>(0));
  EXPECT_EQ(drain(keeps), (Orders{{"f1", 1}}));

  WorkerLoop twice;
  twice.sabotage_for_tests(StageSabotage::kComputeDuplicates);
  twice.admit(farm_order("f1", 1));
  twice.admit(farm_order("f1", 1));
  EXPECT_EQ(drain(twice), (Orders{{"f1", 1}, {"f1", 1}}));
}
