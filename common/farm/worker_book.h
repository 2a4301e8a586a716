#pragma once
/// A worker's bookkeeping as a pure state machine: the orders that reached it (each once,
/// keyed by farm instance and order id), the control sets it holds, and which order is
/// ready to train. Batches in, ready work out; no DDS and no clock inside.

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "experiment/run_key.h"
#include "farm/presence.h"
#include "physics/sensors.h"

namespace updraft::farm {

/// Everything a worker needs for the runs of one order, as the glider sent it.
struct OrderData {
  Instance farm;  ///< the route: who ordered it and who carried it here
  Instance atmosphere;
  Instance glider;
  std::uint64_t order_id = 0;
  std::vector<experiment::RunKey> runs;
  /// Per run: the true w of each training sample (the teacher) and what was measured
  /// flying through it (`window` states per sample).
  std::vector<std::vector<double>> teacher_m_s;
  std::vector<std::vector<physics::FlightMeasurement>> flown;
  /// Control sets that came with the order: (alpha index, measurements over the grid).
  std::vector<std::pair<std::uint32_t, std::vector<physics::FlightMeasurement>>> control;
};

class WorkerBook {
 public:
  enum class Intake { kQueued, kDuplicate };

  /// Takes an order in; its control sets are kept for every later order of that alpha.
  Intake accept(OrderData order);
  /// The oldest order whose control sets are all here, taken off the queue.
  std::optional<OrderData> next();
  /// The control set of an alpha, or nullptr.
  const std::vector<physics::FlightMeasurement>* control(std::size_t alpha_index) const;
  /// Orders held back because a control set has not arrived yet.
  std::size_t waiting() const;
  std::size_t queued() const { return queue_.size(); }
  /// A farm that is gone: its queued orders are dropped (nobody would count them).
  std::size_t forget_farm(const Instance& farm);

 private:
  bool ready(const OrderData& o) const;
  std::deque<OrderData> queue_;
  std::set<std::pair<Instance, std::uint64_t>> seen_;
  std::map<std::size_t, std::vector<physics::FlightMeasurement>> control_;
};

}  // namespace updraft::farm
