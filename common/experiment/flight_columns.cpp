#include "experiment/flight_columns.h"

#include <fmt/format.h>

#include <stdexcept>

namespace updraft::experiment {

namespace {

using M = physics::FlightMeasurement;
// The measurement's members in column order; FlightView::of relies on them being doubles
// laid out one after another.
constexpr double M::*kMembers[kFlightQuantities] = {&M::airspeed_m_s,  &M::horizontal_airspeed_m_s, &M::ground_speed_m_s,
                                                    &M::vertical_speed_m_s, &M::alpha_rad,        &M::lift_to_drag,
                                                    &M::glide_angle_rad, &M::flight_path_angle_rad};
static_assert(sizeof(M) == kFlightQuantities * sizeof(double), "FlightMeasurement is the eight quantities, nothing else");

void check_rows(std::size_t from, std::size_t n, std::size_t states) {
  if (from > states || n > states - from)
    throw std::out_of_range(fmt::format("flight states [{}, {}) past the {} there are", from, from + n, states));
}

}  // namespace

std::size_t column_of(learning::Feature f) {
  const int q = static_cast<int>(f) - 1;
  if (q < 0 || q >= static_cast<int>(kFlightQuantities)) throw std::invalid_argument("column_of: unknown feature");
  return static_cast<std::size_t>(q);
}

FlightView FlightView::of(const std::vector<physics::FlightMeasurement>& measured) {
  FlightView v;
  v.stride = kFlightQuantities;
  v.states = measured.size();
  if (measured.empty()) return v;
  for (std::size_t q = 0; q < kFlightQuantities; ++q) v.column[q] = &(measured.front().*kMembers[q]);
  return v;
}

FlightView FlightView::rows(std::size_t from, std::size_t n) const {
  check_rows(from, n, states);
  FlightView v = *this;
  v.states = n;
  if (n == 0) return v;
  for (auto& c : v.column) c += from * stride;
  return v;
}

physics::FlightMeasurement FlightView::measurement(std::size_t state) const {
  physics::FlightMeasurement m;
  for (std::size_t q = 0; q < kFlightQuantities; ++q) m.*kMembers[q] = at(q, state);
  return m;
}

void FlightColumnsOut::set(std::size_t state, const physics::FlightMeasurement& m) const {
  for (std::size_t q = 0; q < kFlightQuantities; ++q) column[q][state] = m.*kMembers[q];
}

FlightColumnsOut FlightColumnsOut::rows(std::size_t from, std::size_t n) const {
  check_rows(from, n, states);
  FlightColumnsOut o = *this;
  o.states = n;
  if (n == 0) return o;
  for (auto& c : o.column) c += from;
  return o;
}

void FlightTable::resize(std::size_t states) {
  for (auto& c : column) c.resize(states);
}

FlightView FlightTable::view() const {
  FlightView v;
  v.states = states();
  for (std::size_t q = 0; q < kFlightQuantities; ++q) v.column[q] = column[q].data();
  return v;
}

FlightColumnsOut FlightTable::out() {
  FlightColumnsOut o;
  o.states = states();
  for (std::size_t q = 0; q < kFlightQuantities; ++q) o.column[q] = column[q].data();
  return o;
}

FlightTable FlightTable::copy_of(const FlightView& v) {
  FlightTable t;
  t.resize(v.states);
  for (std::size_t q = 0; q < kFlightQuantities; ++q)
    for (std::size_t i = 0; i < v.states; ++i) t.column[q][i] = v.at(q, i);
  return t;
}

}  // namespace updraft::experiment
