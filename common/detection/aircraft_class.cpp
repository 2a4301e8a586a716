#include "detection/aircraft_class.h"

#include <fmt/format.h>

#include "util/error.h"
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

namespace {

constexpr double kKmh = 1.0 / 3.6;

GliderType from_store(const std::string& name, double v1_kmh, double w1, double v2_kmh, double w2, double v3_kmh,
                      double w3, double cruise_kmh, double circling_kmh) {
  const auto polar = SinkPolar::from_points(
      {PolarPoint{v1_kmh * kKmh, w1}, PolarPoint{v2_kmh * kKmh, w2}, PolarPoint{v3_kmh * kKmh, w3}},
      name);
  return {name, polar, cruise_kmh * kKmh, circling_kmh * kKmh, deg_to_rad(40.0)};
}

}  // namespace

std::vector<GliderType> sailplanes() {
  // XCSoar's PolarStore (km/h, m/s): Discus 2b 312 kg; ASK-21 (PIL) 468 kg; Ka 8 290 kg;
  // LS-8 (18 m) 325 kg. Speeds: cruise and circling as pilots fly them.
  return {from_store("discus-2b", 105, 0.66, 150, 1.05, 200, 2.00, 120, 90),
          from_store("ask-21", 74.1, 0.67, 101.9, 0.90, 166.7, 2.68, 100, 80),
          from_store("ka-8", 74.1, 0.76, 101.9, 1.27, 166.7, 4.64, 85, 72),
          from_store("ls-8-18m", 80, 0.51, 94, 0.56, 173, 2.00, 115, 88)};
}

GliderType aircraft_type(const physics::Aircraft& aircraft) {
  const auto polar = SinkPolar::from_aircraft(aircraft);
  const double v_ms = polar.min_sink_airspeed_m_s();
  return {"uav", polar, 1.3 * v_ms, 1.1 * v_ms, deg_to_rad(40.0)};
}

std::vector<GliderType> free_flyers() {
  std::vector<GliderType> out;
  for (const auto c : {AircraftClass::kParaglider, AircraftClass::kHangGlider}) {
    const auto& p = class_profile(c);
    out.push_back({aircraft_class_name(c), p.polar(), p.cruise_m_s, p.circling_m_s, p.circling_bank_rad});
  }
  return out;
}

GliderType glider_type(const std::string& name, const physics::Aircraft& aircraft) {
  if (name == "uav") return aircraft_type(aircraft);
  std::string names = "uav";
  auto known = sailplanes();
  for (auto& t : free_flyers()) known.push_back(t);
  for (auto& t : known) {
    if (t.name == name) return t;
    names += ", " + t.name;
  }
  throw InputError(fmt::format("glider type '{}': unknown; known: {}", name, names));
}

}  // namespace updraft::detection
