// A worker's bookkeeping without a process: orders in, ready work out.
#include "farm/worker_book.h"

#include <gtest/gtest.h>

using namespace updraft::farm;
using updraft::experiment::RunKey;
using updraft::physics::FlightMeasurement;

namespace {

OrderData order(const Instance& farm, std::uint64_t id, std::vector<RunKey> runs, std::vector<std::uint32_t> control = {}) {
  OrderData o;
  o.farm = farm;
  o.order_id = id;
  o.runs = std::move(runs);
  auto buffers = std::make_shared<OrderBuffers>();
  buffers->states.resize(o.runs.size() + 3 * control.size());
  // Each state's airspeed says where it is: 100 * alpha + position in its control set.
  for (std::size_t j = 0; j < control.size(); ++j)
    for (std::size_t k = 0; k < 3; ++k) buffers->states.column[0][o.runs.size() + 3 * j + k] = 100.0 * control[j] + k;
  buffers->teacher_m_s.assign(o.runs.size(), 1.0);
  const auto all = buffers->states.view();
  o.training_samples = 1;
  for (std::size_t i = 0; i < o.runs.size(); ++i) {
    o.teacher_m_s.push_back(buffers->teacher_m_s.data() + i);
    o.flown.push_back(all.rows(i, 1));
  }
  for (std::size_t j = 0; j < control.size(); ++j) o.control.emplace_back(control[j], all.rows(o.runs.size() + 3 * j, 3));
  o.buffers = std::move(buffers);
  return o;
}

TEST(WorkerBook, AnOrderWithItsControlSetIsReadyAtOnce) {
  WorkerBook book;
  EXPECT_EQ(book.accept(order("f", 1, {{0, 0}, {0, 1}}, {0})), WorkerBook::Intake::kQueued);
  const auto o = book.next();
  ASSERT_TRUE(o);
  EXPECT_EQ(o->order_id, 1u);
  ASSERT_NE(book.control(0), nullptr);
  EXPECT_EQ(book.control(0)->states(), 3u);
  // The book's own copy of the control rows, not the order's buffers (gone with the order)
  EXPECT_EQ(book.control(0)->column[0], (std::vector<double>{0.0, 1.0, 2.0}));
  EXPECT_FALSE(book.next());
}

TEST(WorkerBook, AnOrderWaitsForAControlSetThatIsStillOnItsWay) {
  WorkerBook book;
  // Order 2 (without control) overtakes order 1 (with it) on another route.
  book.accept(order("f", 2, {{1, 4}}));
  EXPECT_FALSE(book.next());
  EXPECT_EQ(book.waiting(), 1u);
  book.accept(order("f", 1, {{1, 0}}, {1}));
  auto first = book.next();
  auto second = book.next();
  ASSERT_TRUE(first && second);
  EXPECT_EQ(first->order_id, 2u) << "the older order goes first once it can";
  EXPECT_EQ(second->order_id, 1u);
  EXPECT_EQ(book.waiting(), 0u);
}

TEST(WorkerBook, TheSameOrderTwiceIsTakenOnceButAnotherFarmsIsNew) {
  WorkerBook book;
  EXPECT_EQ(book.accept(order("f", 7, {{0, 0}}, {0})), WorkerBook::Intake::kQueued);
  EXPECT_EQ(book.accept(order("f", 7, {{0, 0}}, {0})), WorkerBook::Intake::kDuplicate);
  EXPECT_EQ(book.accept(order("restarted-farm", 7, {{0, 0}}, {0})), WorkerBook::Intake::kQueued);
  EXPECT_EQ(book.queued(), 2u);
}

TEST(WorkerBook, ALostFarmsQueuedOrdersAreDropped) {
  WorkerBook book;
  book.accept(order("gone", 1, {{0, 0}}, {0}));
  book.accept(order("gone", 2, {{0, 1}}));
  book.accept(order("alive", 1, {{0, 2}}));
  EXPECT_EQ(book.forget_farm("gone"), 2u);
  const auto o = book.next();
  ASSERT_TRUE(o);
  EXPECT_EQ(o->farm, "alive");
  EXPECT_NE(book.control(0), nullptr) << "control sets depend on the sweep, not the farm: kept";
}

}  // namespace
