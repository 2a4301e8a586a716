// The stage template in one process (Fast DDS delivers within it): a stage answers what is
// routed through it into the partition of the next instance of the route, drops what is
// routed through another instance, holds what its book holds, and drops a lost farm's orders.
#include "pipeline/stage.h"
#include "pipeline/stages.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstring>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "experiment/run.h"
#include "farm/worker_book.h"
#include "pipeline/wire.h"
#include "support/paths.h"

namespace {

namespace dds = updraft::dds;
namespace pipeline = updraft::pipeline;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;
namespace experiment = updraft::experiment;
using namespace std::chrono_literals;

constexpr int kStageDomain = 182;  // and the next two
constexpr int kWorkerStopDomain = 200;  // a participant alone: no peer
using updraft::test::kQuick;

const std::string kWorker = "0123456789abcdef01234567";
const std::string kOtherInstance = "fedcba9876543210fedcba98";

/// An air batch of order `order_id`: `runs` runs of alpha 1 from `first_run` on (with alpha
/// 1's control set or not), ordered by `farm`, from atmosphere `atmosphere` (the writer's
/// instance: the wire checks the sender) through glider `glider` to worker `worker`.
sweep::AirBatch air_of(const experiment::SweepPlan& plan, std::uint64_t order_id, const std::string& farm,
                       const std::string& atmosphere, const std::string& glider, const std::string& worker = kWorker,
                       unsigned first_run = 0, unsigned runs = 2, bool with_control = false) {
  sweep::AirBatch air;
  air.sweep_id(pipeline::sweep_id_of(plan));
  air.route().farm(farm);
  air.route().atmosphere(atmosphere);
  air.route().glider(glider);
  air.route().worker(worker);
  air.order_id(order_id);
  for (unsigned r = first_run; r < first_run + runs; ++r) {
    sweep::RunRef ref;
    ref.alpha_index(1);
    ref.run_index(r);
    air.runs().push_back(ref);
  }
  if (with_control) air.control_alphas({1});
  pipeline::fill_air(air, plan);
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
  Serving(pipeline::ServiceContext& ctx, pipeline::StageSpec<In, Out, Book> spec) : stage_(ctx, std::move(spec)), stop_(ctx.stop) {
    thread_ = std::thread([this] { stage_.run(); });
  }
  ~Serving() {
    stop_.request_stop();
    thread_.join();
  }

 private:
  pipeline::Stage<In, Out, Book> stage_;
  dds::StopSignal& stop_;
  std::thread thread_;
};

struct Fixture {
  experiment::SweepPlan plan{{experiment::load_experiment(kQuick)}};
  std::string sweep_id = pipeline::sweep_id_of(plan);
  dds::StopSignal stop;
  dds::Participant participant;
  pipeline::ServiceContext ctx;
  explicit Fixture(int domain)
      : participant(domain, dds::resolve_profiles_file(""), "stage"),
        ctx{plan, plan.variant(0), sweep_id, participant, stop, "t", participant.instance()} {}
};

TEST(Stage, AnswersWhatIsRoutedThroughItIntoTheNextInstancesPartitionAndDropsTheRest) {
  // GIVEN a glider stage, a writer into its partition and a reader of worker kWorker's
  Fixture f(kStageDomain);
  Outputs got;
  dds::Participant peer(kStageDomain, dds::resolve_profiles_file(""), "peer");
  dds::Reader<sweep::FlightStateBatch> reader(
      peer, [&](sweep::FlightStateBatch& b, const auto&) { got.take(b); }, {dds::partition_of("worker", kWorker)});
  dds::Writer<sweep::AirBatch> writer(peer, {dds::partition_of("glider", f.ctx.instance)});
  Serving serving(f.ctx, pipeline::glider_stage(f.plan));
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  // WHEN an order routed through another glider comes first, then one routed through this one,
  // then one of another sweep
  ASSERT_TRUE(writer.write(air_of(f.plan, 1, kWorker, peer.instance(), kOtherInstance)));
  const auto sent = air_of(f.plan, 2, kWorker, peer.instance(), f.ctx.instance);
  ASSERT_TRUE(writer.write(sent));
  auto foreign = air_of(f.plan, 3, kWorker, peer.instance(), f.ctx.instance);
  foreign.sweep_id("s-0000000000000000");
  ASSERT_TRUE(writer.write(foreign));
  auto last = air_of(f.plan, 4, kWorker, peer.instance(), f.ctx.instance);
  last.runs()[1].run_index(5);  // other runs than order 2's
  pipeline::fill_air(last, f.plan);
  ASSERT_TRUE(writer.write(last));
  // THEN order 2 is answered with the model's flight states and its order's head, in kWorker's
  // partition; 1 and 3, which came before 4 through the same reliable writer, never are
  ASSERT_TRUE(got.wait_for_order(4, 20s));
  std::lock_guard lock(got.mutex);
  EXPECT_EQ(got.by_order.count(1), 0u);
  EXPECT_EQ(got.by_order.count(3), 0u);
  // (every field: the reused output sample carries nothing over from order 2 into 4)
  using Sent = std::pair<std::uint64_t, const sweep::AirBatch*>;
  for (const auto& [id, sent_air] : {Sent{2, &sent}, Sent{4, &last}}) {
    ASSERT_EQ(got.by_order.count(id), 1u) << id;
    sweep::FlightStateBatch expected;
    expected.sweep_id(f.sweep_id);
    pipeline::copy_order_head(*sent_air, expected);
    pipeline::fill_flight(expected, *sent_air, f.plan);
    EXPECT_FALSE(expected.airspeed_m_s().empty());
    EXPECT_TRUE(got.by_order.at(id) == expected) << "order " << id;
  }
}

/// A book that holds everything until told to let go, and counts what a lost farm cost it.
struct HoldingBook {
  static inline std::atomic<bool> release{false};
  static inline std::atomic<int> accepted{0};
  static inline std::atomic<int> forgotten{0};
  pipeline::ArrivalOrder<sweep::AirBatch> held;
  farm::Intake accept(sweep::AirBatch a) {
    ++accepted;
    return held.accept(std::move(a));
  }
  std::optional<sweep::AirBatch> next() { return release.load() ? held.next() : std::nullopt; }
  std::size_t waiting() const { return release.load() ? 0 : 1; }
  std::size_t forget_farm(const farm::Instance& f) {
    const std::size_t n = held.forget_farm(f);
    forgotten += static_cast<int>(n);
    return n;
  }
};

/// Polls `done` every 10 ms for up to 20 s; its last value.
template <class Done>
bool eventually(Done&& done) {
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  while (!done() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(10ms);
  return done();
}

TEST(Stage, HoldsWhatItsBookHoldsAndDropsTheOrdersOfAFarmThatIsLost) {
  // GIVEN a stage whose book holds its orders, watching the farms, and a farm whose
  // liveliness is asserted until it goes (its lease must not run out on its own)
  Fixture f(kStageDomain + 1);
  Outputs got;
  dds::Participant peer(kStageDomain + 1, dds::resolve_profiles_file(""), "peer");
  auto farm_presence = std::make_unique<dds::Presence>(peer, farm::Role::kFarm, "farm", f.sweep_id);
  std::atomic<bool> farm_alive{true};
  std::thread farm_loop([&] {
    while (farm_alive.load()) {
      farm_presence->assert_alive();
      std::this_thread::sleep_for(50ms);
    }
  });
  const std::string farm_instance = peer.instance();
  dds::Reader<sweep::FlightStateBatch> reader(
      peer, [&](sweep::FlightStateBatch& b, const auto&) { got.take(b); }, {dds::partition_of("worker", kWorker)});
  dds::Writer<sweep::AirBatch> writer(peer, {dds::partition_of("glider", f.ctx.instance)});
  const auto glider = pipeline::glider_stage(f.plan);
  auto spec = pipeline::StageSpec<sweep::AirBatch, sweep::FlightStateBatch, HoldingBook>();
  spec.role = glider.role;
  spec.input_what = glider.input_what;
  spec.next_role = glider.next_role;
  spec.self = glider.self;
  spec.next = glider.next;
  spec.compute = [&](const sweep::AirBatch& air, sweep::FlightStateBatch& out, const HoldingBook&, pipeline::StageSteps& s) {
    return glider.compute(air, out, pipeline::ArrivalOrder<sweep::AirBatch>(), s);
  };
  spec.watched = {farm::Role::kFarm};
  HoldingBook::release = false;
  HoldingBook::accepted = 0;
  HoldingBook::forgotten = 0;
  Serving serving(f.ctx, spec);
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  ASSERT_TRUE(eventually([&] { return farm_presence->matched() == 1; })) << "the stage's watch never matched the farm";
  // WHEN two orders of the live farm and one of another farm arrive and are held
  ASSERT_TRUE(writer.write(air_of(f.plan, 1, farm_instance, farm_instance, f.ctx.instance)));
  ASSERT_TRUE(writer.write(air_of(f.plan, 2, farm_instance, farm_instance, f.ctx.instance)));
  ASSERT_TRUE(writer.write(air_of(f.plan, 3, kOtherInstance, farm_instance, f.ctx.instance)));
  ASSERT_TRUE(eventually([] { return HoldingBook::accepted.load() == 3; }));
  EXPECT_EQ(HoldingBook::forgotten.load(), 0) << "a farm kept alive was taken for lost";
  // and the farm's presence writer goes
  farm_alive = false;
  farm_loop.join();
  farm_presence.reset();
  // THEN its two orders are dropped from the book, and when the book lets go only the other
  // farm's order is answered
  EXPECT_TRUE(eventually([] { return HoldingBook::forgotten.load() == 2; })) << HoldingBook::forgotten.load();
  HoldingBook::release = true;
  f.stop.notify();
  ASSERT_TRUE(got.wait_for_order(3, 20s));
  std::lock_guard lock(got.mutex);
  EXPECT_EQ(got.by_order.size(), 1u);
}

/// That order flown, from glider `glider` (the writer) to worker `worker`, ordered by
/// kOtherInstance.
sweep::FlightStateBatch flown(const experiment::SweepPlan& plan, std::uint64_t order_id, unsigned first_run,
                              unsigned runs, bool with_control, const std::string& glider, const std::string& worker) {
  const auto air =
      air_of(plan, order_id, kOtherInstance, kOtherInstance, glider, worker, first_run, runs, with_control);
  sweep::FlightStateBatch b;
  b.sweep_id(air.sweep_id());
  pipeline::copy_order_head(air, b);
  pipeline::fill_flight(b, air, plan);
  return b;
}

/// What the farm's partition received: every result sample, by order id.
struct Results {
  std::mutex mutex;
  std::condition_variable cv;
  std::map<std::uint64_t, std::vector<sweep::RunResults>> by_order;
  std::vector<std::uint64_t> arrival;
  void take(sweep::RunResults& r) {
    std::lock_guard lock(mutex);
    arrival.push_back(r.order_id());
    by_order[r.order_id()].push_back(std::move(r));
    cv.notify_all();
  }
  bool wait_for_order(std::uint64_t id, std::chrono::seconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return by_order.count(id) > 0; });
  }
};

TEST(Stage, TheWorkersStageHoldsAnOrderForItsControlSetAndTrainsTheInProcessBits) {
  // GIVEN a worker stage training 2 lanes at a time, and the farm's reader
  Fixture f(kStageDomain + 2);
  Results got;
  dds::Participant peer(kStageDomain + 2, dds::resolve_profiles_file(""), "peer");
  dds::Reader<sweep::RunResults> reader(
      peer, [&](sweep::RunResults& r, const auto&) { got.take(r); }, {dds::partition_of("farm", kOtherInstance)});
  dds::Writer<sweep::FlightStateBatch> writer(peer, {dds::partition_of("worker", f.ctx.instance)});
  pipeline::WorkerTraining training(f.plan, f.ctx.instance, 2);
  Serving serving(f.ctx, training.spec());
  ASSERT_TRUE(writer.wait_for_readers(1, 20s));
  // WHEN order 1 (3 runs: two lane groups) comes without alpha 1's control set, order 2 (1
  // run) brings it twice over (a duplicate), and order 3 (1 run) follows
  ASSERT_TRUE(writer.write(flown(f.plan, 1, 0, 3, false, peer.instance(), f.ctx.instance)));
  const auto second = flown(f.plan, 2, 3, 1, true, peer.instance(), f.ctx.instance);
  ASSERT_TRUE(writer.write(second));
  ASSERT_TRUE(writer.write(second));
  ASSERT_TRUE(writer.write(flown(f.plan, 3, 4, 1, false, peer.instance(), f.ctx.instance)));
  // THEN each order is answered once, order 1 (held until the control set came) first, with
  // the bits the in-process sweep computes for each run
  ASSERT_TRUE(got.wait_for_order(3, 60s));
  std::lock_guard lock(got.mutex);
  ASSERT_EQ(got.by_order.size(), 3u);
  EXPECT_EQ(got.arrival, (std::vector<std::uint64_t>{1, 2, 3}));
  const auto& spec = f.plan.variant(0);
  const std::size_t grid = experiment::outputs_per_run(spec);
  unsigned run = 0;
  for (std::uint64_t order = 1; order <= 3; ++order) {
    ASSERT_EQ(got.by_order[order].size(), 1u) << "order " << order;
    const auto& r = got.by_order[order].front();
    EXPECT_EQ(r.route().worker(), f.ctx.instance);
    EXPECT_EQ(r.grid_points(), grid);
    ASSERT_EQ(r.outputs().size(), r.runs().size() * grid);
    for (std::size_t i = 0; i < r.runs().size(); ++i, ++run) {
      EXPECT_EQ(r.runs()[i].run_index(), run);
      const auto expected = experiment::execute_run(spec, {1, run});
      const std::vector<double> got_run(r.outputs().begin() + static_cast<std::ptrdiff_t>(i * grid),
                                        r.outputs().begin() + static_cast<std::ptrdiff_t>((i + 1) * grid));
      EXPECT_EQ(std::memcmp(got_run.data(), expected.data(), grid * sizeof(double)), 0) << "run " << run;
    }
  }
  EXPECT_EQ(run, 5u);
}

TEST(Stage, AWorkerAskedToStopBeforeAnOrdersLaneGroupsAreDoneComputesNothingOfIt) {
  // GIVEN a worker's training, 2 lanes at a time, and an order of 3 runs (two lane groups)
  // with its control set, taken from the worker's book
  Fixture f(kWorkerStopDomain);
  pipeline::WorkerTraining training(f.plan, f.ctx.instance, 2);
  farm::WorkerBook book;
  ASSERT_EQ(book.accept(pipeline::order_data_of(flown(f.plan, 1, 0, 3, true, kOtherInstance, f.ctx.instance))),
            farm::Intake::kQueued);
  const auto order = book.next();
  ASSERT_TRUE(order);
  dds::KeptAlive presence(f.participant, farm::Role::kWorker, "t", f.sweep_id, 2);
  pipeline::StageSteps steps(f.stop, presence);
  // WHEN it computes the order with a stop asked for, and again once the stop is taken back
  f.stop.request_stop();
  sweep::RunResults stopped;
  const bool stopped_done = training.compute(*order, stopped, book, steps);
  f.stop.reset();
  sweep::RunResults done;
  const bool done_done = training.compute(*order, done, book, steps);
  // THEN the stopped compute says it wrote nothing; the other answers every run
  EXPECT_FALSE(stopped_done);
  EXPECT_TRUE(done_done);
  EXPECT_EQ(done.outputs().size(), 3 * experiment::outputs_per_run(f.plan.variant(0)));
}

}  // namespace
