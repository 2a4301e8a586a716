#include "detection/aircraft_class.h"

#include <fmt/format.h>

#include "util/units.h"

namespace updraft::detection {

namespace {

ClassProfile profile(AircraftClass c, std::array<std::array<double, 2>, 3> points_kmh, double cruise_kmh,
                     double circling_kmh, double bank_deg, double min_kmh, double max_kmh) {
  ClassProfile p;
  p.aircraft_class = c;
  for (std::size_t i = 0; i < 3; ++i) p.polar_points[i] = {kmh_to_m_s(points_kmh[i][0]), points_kmh[i][1]};
  p.cruise_m_s = kmh_to_m_s(cruise_kmh);
  p.circling_m_s = kmh_to_m_s(circling_kmh);
  p.circling_bank_rad = deg_to_rad(bank_deg);
  p.min_airspeed_m_s = kmh_to_m_s(min_kmh);
  p.max_airspeed_m_s = kmh_to_m_s(max_kmh);
  return p;
}

}  // namespace

const char* aircraft_class_name(AircraftClass c) {
  switch (c) {
    case AircraftClass::kSailplane: return "sailplane";
    case AircraftClass::kParaglider: return "paraglider";
    case AircraftClass::kHangGlider: return "hang-glider";
  }
  return "?";
}

SinkPolar ClassProfile::polar() const {
  return SinkPolar::from_points(polar_points, fmt::format("the {} polar", aircraft_class_name(aircraft_class)));
}

std::string ClassProfile::polar_text() const {
  std::string s;
  for (const auto& p : polar_points)
    s += fmt::format("{}{:.0f}:{:.2f}", s.empty() ? "" : ",", m_s_to_kmh(p.airspeed_m_s), p.sink_m_s);
  return s;
}

const ClassProfile& class_profile(AircraftClass c) {
  // Cruise and circling speeds as pilots of each class fly them; the bank of a circle in a
  // thermal (a sailplane at 40 deg, the slower wings at 25-30 deg turn on radii of 15-25 m).
  static const ClassProfile kSailplane =
      profile(AircraftClass::kSailplane, {{{105, 0.66}, {150, 1.05}, {200, 2.00}}}, 120, 90, 40, 60, 280);
  static const ClassProfile kParaglider =
      profile(AircraftClass::kParaglider, {{{32, 1.00}, {39, 1.15}, {52, 2.00}}}, 38, 33, 25, 18, 75);
  static const ClassProfile kHangGlider =
      profile(AircraftClass::kHangGlider, {{{38, 0.90}, {50, 1.05}, {80, 2.30}}}, 55, 40, 30, 25, 130);
  switch (c) {
    case AircraftClass::kParaglider: return kParaglider;
    case AircraftClass::kHangGlider: return kHangGlider;
    case AircraftClass::kSailplane: break;
  }
  return kSailplane;
}

}  // namespace updraft::detection
