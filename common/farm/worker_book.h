#pragma once
/// A worker's bookkeeping as a pure state machine: the orders that reached it (each once,
/// keyed by farm instance and order id), the control sets it holds, and which order is
/// ready to train. Batches in, ready work out; no DDS and no clock inside.

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "experiment/flight_columns.h"
#include "experiment/run_key.h"
#include "farm/presence.h"
#include "physics/sensors.h"

namespace updraft::farm {

/// The arrays of a flight-state batch, taken over from the received sample (moved out of it,
/// not copied): the order's flight states in columns (experiment/order.h's layout) and the
/// teacher values of its runs' training sets.
struct OrderBuffers {
  experiment::FlightTable states;
  std::vector<double> teacher_m_s;  ///< runs x training samples
};

/// Everything a worker needs for the runs of one order, as the glider sent it: views into the
/// buffers it shares, which train in place.
struct OrderData {
  Instance farm;  ///< the route: who ordered it and who carried it here
  Instance atmosphere;
  Instance glider;
  std::uint64_t order_id = 0;
  std::vector<experiment::RunKey> runs;
  std::shared_ptr<const OrderBuffers> buffers;  ///< what the views below point into
  /// Per run: the true w of each of its `training_samples` training samples (the teacher)
  /// and what was measured flying through them (`window` states per sample, or one).
  std::size_t training_samples = 0;
  std::vector<const double*> teacher_m_s;
  std::vector<experiment::FlightView> flown;
  /// Control sets that came with the order: (alpha index, measurements over the grid).
  std::vector<std::pair<std::uint32_t, experiment::FlightView>> control;
};

/// What became of an order offered to a book.
enum class Intake { kQueued, kDuplicate };

class WorkerBook {
 public:
  using Intake = farm::Intake;

  /// Takes an order in; its control sets are kept for every later order of that alpha.
  Intake accept(OrderData order);
  /// The oldest order whose control sets are all here, taken off the queue.
  std::optional<OrderData> next();
  /// The control set of an alpha (a copy the book keeps: control sets are small, and the
  /// order they came with need not outlive its training), or nullptr.
  const experiment::FlightTable* control(std::size_t alpha_index) const;
  /// Orders held back because a control set has not arrived yet.
  std::size_t waiting() const;
  std::size_t queued() const { return queue_.size(); }
  /// A farm that is gone: its queued orders are dropped (nobody would count them).
  std::size_t forget_farm(const Instance& farm);

 private:
  bool ready(const OrderData& o) const;
  std::deque<OrderData> queue_;
  std::set<std::pair<Instance, std::uint64_t>> seen_;
  std::map<std::size_t, experiment::FlightTable> control_;
};

}  // namespace updraft::farm
