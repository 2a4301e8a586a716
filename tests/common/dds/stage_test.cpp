// The stage template in one process (Fast DDS delivers within it): a stage answers what is
// routed through it into the partition of the next instance of the route, drops what is
// routed through another instance, holds what its book holds, and drops a lost farm's orders.
#include "dds/stage.h"
#include "dds/stages.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"

namespace {

namespace dds = updraft::dds;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;
namespace experiment = updraft::experiment;
using namespace std::chrono_literals;

constexpr int kDomain = 187;
const std::string kQuick = UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto";

const std::string kWorker = "0123456789abcdef01234567";
const std::string kOtherInstance = "fedcba9876543210fedcba98";

/// An air batch of order `order_id`: two runs of alpha 1, ordered by `farm`, from atmosphere
/// `atmosphere` (the writer's instance: the wire checks the sender) through glider `glider`
/// to worker kWorker.
sweep::AirBatch air_of(const experiment::SweepPlan& plan, std::uint64_t order_id, const std::string& farm,
                       const std::string& atmosphere, const std::string& glider) {
  sweep::AirBatch air;
  air.sweep_id(dds::sweep_id_of(plan));
  air.route().farm(farm);
  air.route().atmosphere(atmosphere);
  air.route().glider(glider);
  air.route().worker(kWorker);
  air.order_id(order_id);
  for (unsigned r = 0; r < 2; ++r) {
    sweep::RunRef ref;
    ref.alpha_index(1);
    ref.run_index(r);
    air.runs().push_back(ref);
  }
  dds::fill_air(air, plan);
  return air;
}

/// What the next stage's partition received, by order id.
struct Outputs {
  std::mutex mutex;
  std::condition_variable cv;
  std::map<std::uint64_t, sweep::FlightStateBatch> by_order;
  void take(sweep::FlightStateBatch& b) {
    std::lock_guard lock(mutex);
    by_order[b.order_id()] = std::move(b);
    cv.notify_all();
  }
  bool wait_for_order(std::uint64_t id, std::chrono::seconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return by_order.count(id) > 0; });
  }
};

/// A stage serving on its own thread, stopped and joined when it goes out of scope.
template <class In, class Out, class Book>
class Serving {
 public:
  Serving(dds::ServiceContext& ctx, dds::StageSpec<In, Out, Book> spec) : stage_(ctx, std::move(spec)), stop_(ctx.stop) {
    thread_ = std::thread([this] { stage_.run(); });
  }
  ~Serving() {
    stop_.request_stop();
    thread_.join();
  }

 private:
  dds::Stage<In, Out, Book> stage_;
  dds::StopSignal& stop_;
  std::thread thread_;
};

struct Fixture {
  experiment::SweepPlan plan{{experiment::load_experiment(kQuick)}};
  std::string sweep_id = dds::sweep_id_of(plan);
  dds::StopSignal stop;
  dds::Participant participant;
  dds::ServiceContext ctx;
  explicit Fixture(int domain)
      : participant(domain, dds::resolve_profiles_file(""), "stage"),
        ctx{plan, plan.variant(0), sweep_id, participant, stop, "t", participant.instance()} {}
};

TEST(Stage, AnswersWhatIsRoutedThroughItIntoTheNextInstancesPartitionAndDropsTheRest) {
  // GIVEN a glider stage, a writer into its partition and a reader of worker kWorker's
  Fixture f(kDomain);
  Outputs got;
  dds::Participant peer(kDomain, dds::resolve_profiles_file(""), "peer");
  dds::Reader<sweep::FlightStateBatch> reader(
      peer, [&](sweep::FlightStateBatch& b, const auto&) { got.take(b); }, {dds::partition_of("worker", kWorker)});
  dds::Writer<sweep::AirBatch> writer(peer, {dds::partition_of("glider", f.ctx.instance)});
  Serving serving(f.ctx, dds::glider_stage(f.plan));
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  // WHEN an order routed through another glider comes first, then one routed through this one,
  // then one of another sweep
  ASSERT_TRUE(writer.write(air_of(f.plan, 1, kWorker, peer.instance(), kOtherInstance)));
  const auto sent = air_of(f.plan, 2, kWorker, peer.instance(), f.ctx.instance);
  ASSERT_TRUE(writer.write(sent));
  auto foreign = air_of(f.plan, 3, kWorker, peer.instance(), f.ctx.instance);
  foreign.sweep_id("s-0000000000000000");
  ASSERT_TRUE(writer.write(foreign));
  ASSERT_TRUE(writer.write(air_of(f.plan, 4, kWorker, peer.instance(), f.ctx.instance)));
  // THEN order 2 is answered with the model's flight states and its order's head, in kWorker's
  // partition; 1 and 3, which came before 4 through the same reliable writer, never are
  ASSERT_TRUE(got.wait_for_order(4, 20s));
  std::lock_guard lock(got.mutex);
  EXPECT_EQ(got.by_order.count(1), 0u);
  EXPECT_EQ(got.by_order.count(3), 0u);
  ASSERT_EQ(got.by_order.count(2), 1u);
  const auto& out = got.by_order.at(2);
  sweep::FlightStateBatch expected;
  dds::copy_order_head(sent, expected);
  dds::fill_flight(expected, sent, f.plan);
  EXPECT_EQ(out.sweep_id(), f.sweep_id);
  EXPECT_EQ(out.route().glider(), f.ctx.instance);
  EXPECT_EQ(out.runs().size(), 2u);
  EXPECT_EQ(out.airspeed_m_s(), expected.airspeed_m_s());
  EXPECT_EQ(out.teacher_vertical_air_m_s(), expected.teacher_vertical_air_m_s());
  EXPECT_FALSE(out.airspeed_m_s().empty());
}

/// A book that holds everything until told to let go, and counts what a lost farm cost it.
struct HoldingBook {
  static inline std::atomic<bool> release{false};
  static inline std::atomic<int> forgotten{0};
  dds::ArrivalOrder<sweep::AirBatch> held;
  farm::Intake accept(sweep::AirBatch a) { return held.accept(std::move(a)); }
  std::optional<sweep::AirBatch> next() { return release.load() ? held.next() : std::nullopt; }
  std::size_t waiting() const { return release.load() ? 0 : 1; }
  std::size_t forget_farm(const farm::Instance& f) {
    const std::size_t n = held.forget_farm(f);
    forgotten += static_cast<int>(n);
    return n;
  }
};

TEST(Stage, HoldsWhatItsBookHoldsAndDropsTheOrdersOfAFarmThatIsLost) {
  // GIVEN a stage whose book holds its orders, watching the farms
  Fixture f(kDomain + 1);
  Outputs got;
  dds::Participant peer(kDomain + 1, dds::resolve_profiles_file(""), "peer");
  auto farm_presence = std::make_unique<dds::Presence>(peer, farm::Role::kFarm, "farm", f.sweep_id);
  farm_presence->assert_alive();
  const std::string farm_instance = peer.instance();
  dds::Reader<sweep::FlightStateBatch> reader(
      peer, [&](sweep::FlightStateBatch& b, const auto&) { got.take(b); }, {dds::partition_of("worker", kWorker)});
  dds::Writer<sweep::AirBatch> writer(peer, {dds::partition_of("glider", f.ctx.instance)});
  auto spec = dds::StageSpec<sweep::AirBatch, sweep::FlightStateBatch, HoldingBook>();
  const auto glider = dds::glider_stage(f.plan);
  {
    spec.role = glider.role;
    spec.input_what = glider.input_what;
    spec.next_role = glider.next_role;
    spec.self = glider.self;
    spec.next = glider.next;
    spec.compute = [&](const sweep::AirBatch& air, sweep::FlightStateBatch& out, const HoldingBook&, dds::StageSteps& s) {
      return glider.compute(air, out, dds::ArrivalOrder<sweep::AirBatch>(), s);
    };
  }
  spec.watched = {farm::Role::kFarm};
  HoldingBook::release = false;
  HoldingBook::forgotten = 0;
  Serving serving(f.ctx, spec);
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (farm_presence->matched() == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(farm_presence->matched(), 1) << "the stage's watch never matched the farm's presence";
  // WHEN two orders of the live farm and one of a farm that has gone arrive and are held
  ASSERT_TRUE(writer.write(air_of(f.plan, 1, farm_instance, farm_instance, f.ctx.instance)));
  ASSERT_TRUE(writer.write(air_of(f.plan, 2, farm_instance, farm_instance, f.ctx.instance)));
  ASSERT_TRUE(writer.write(air_of(f.plan, 3, kOtherInstance, farm_instance, f.ctx.instance)));
  // (and the farm's status sample, sent on the match, has long reached the watch)
  EXPECT_FALSE(got.wait_for_order(1, 1s));  // held: nothing answered
  // and the farm's presence writer goes
  farm_presence.reset();
  while (HoldingBook::forgotten.load() == 0 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(20ms);
  // THEN its two orders are dropped from the book, and when the book lets go only the other
  // farm's order is answered
  EXPECT_EQ(HoldingBook::forgotten.load(), 2);
  HoldingBook::release = true;
  f.stop.notify();
  ASSERT_TRUE(got.wait_for_order(3, 20s));
  std::lock_guard lock(got.mutex);
  EXPECT_EQ(got.by_order.size(), 1u);
}

}  // namespace
