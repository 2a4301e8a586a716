#pragma once
/// Flight states the way the kernel reads them, the glider writes them and the wire carries
/// them: column by column, one array of doubles per measured quantity. A flight-state batch's
/// eight arrays are such columns; training reads them in place (no unpack into per-sample
/// structs, no repack). A vector of physics::FlightMeasurement is viewed the same way with a
/// stride, so one input builder serves both.

#include <array>
#include <cstddef>
#include <vector>

#include "learning/features.h"
#include "physics/sensors.h"

namespace updraft::experiment {

/// The measured quantities, in column order: physics::FlightMeasurement's members in their
/// order, which is learning::Feature 1..8.
constexpr std::size_t kFlightQuantities = 8;

/// The column (0-based quantity) a feature reads.
std::size_t column_of(learning::Feature f);

/// Read-only view of `states` flight states: quantity q of state i is column[q][i * stride].
/// It owns nothing; whoever made it keeps the storage alive.
struct FlightView {
  std::array<const double*, kFlightQuantities> column{};
  std::size_t stride = 1;  ///< in doubles: 1 for columns, 8 for a vector of measurements
  std::size_t states = 0;

  /// A vector of measurements, viewed in place.
  static FlightView of(const std::vector<physics::FlightMeasurement>& measured);
  /// States [from, from + n); throws std::out_of_range past the end.
  FlightView rows(std::size_t from, std::size_t n) const;
  double at(std::size_t quantity, std::size_t state) const { return column[quantity][state * stride]; }
  physics::FlightMeasurement measurement(std::size_t state) const;
};

/// Writable columns (stride 1): where fly_into() puts what the aircraft measures.
struct FlightColumnsOut {
  std::array<double*, kFlightQuantities> column{};
  std::size_t states = 0;

  void set(std::size_t state, const physics::FlightMeasurement& m) const;
  /// States [from, from + n); throws std::out_of_range past the end.
  FlightColumnsOut rows(std::size_t from, std::size_t n) const;
};

/// Columns that own their storage (the in-process sweep, a worker's control sets).
struct FlightTable {
  std::array<std::vector<double>, kFlightQuantities> column;

  /// Keeps the capacity of a table that is reused.
  void resize(std::size_t states);
  std::size_t states() const { return column[0].size(); }
  FlightView view() const;
  FlightColumnsOut out();
  /// A copy of what `v` shows.
  static FlightTable copy_of(const FlightView& v);
};

}  // namespace updraft::experiment
