#include "flightlog/igc_writer.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace updraft::flightlog {

namespace {

std::string field(long v, unsigned width, const std::string& what) {
  const std::string s = v < 0 ? fmt::format("-{:0{}}", -v, width - 1) : fmt::format("{:0{}}", v, width);
  if (s.size() != width) throw std::invalid_argument(fmt::format("IGC {}: {} does not fit {} characters", what, v, width));
  return s;
}

/// The hemisphere by the value as written: what rounds to 0 is N or E, not "S 0", which
/// reads back as -0 and is written again as N (the IGC round-trip fuzzer checks this).
bool south_or_west(double deg, long d, long m) { return deg < 0 && (d != 0 || m != 0); }

}  // namespace

std::pair<long, long> degrees_minutes(double deg) {
  const double a = std::abs(deg);
  long d = static_cast<long>(a);
  long m = std::lround((a - static_cast<double>(d)) * 60000.0);
  if (m >= 60000) {
    ++d;
    m -= 60000;
  }
  return {d, m};
}

double as_recorded_deg(double deg) {
  const auto [d, m] = degrees_minutes(deg);
  const double back = static_cast<double>(d) + static_cast<double>(m) / 60000.0;
  return south_or_west(deg, d, m) ? -back : back;
}

std::vector<Extension> lx_extensions(bool with_tas) {
  std::vector<Extension> e{{"FXA", 36, 38}};
  if (with_tas) {
    e.push_back({"TAS", 39, 43});
    e.push_back({"GSP", 44, 48});
    e.push_back({"TRT", 49, 51});
    e.push_back({"VAT", 52, 56});
  }
  return e;
}

std::string igc_text(const Flight& f) {
  std::string out = "AXSMUPDRAFT\r\n";
  out += fmt::format("HFDTEDATE:{:02}{:02}{:02},01\r\n", f.day, f.month, f.year % 100);
  out += "HFFXA035\r\n";
  out += "HFPLTPILOTINCHARGE:updraft simulate\r\n";
  out += fmt::format("HFGTYGLIDERTYPE:{}\r\n", f.glider_type);
  out += fmt::format("HFCIDCOMPETITIONID:{}\r\n", f.competition_id);
  out += "HFDTMGPSDATUM:WGS84\r\n";
  if (!f.extensions.empty()) {
    out += fmt::format("I{:02}", f.extensions.size());
    for (const auto& e : f.extensions) out += fmt::format("{:02}{:02}{}", e.first, e.last, e.code);
    out += "\r\n";
  }
  for (const auto& x : f.fixes) {
    const std::int64_t day_s = (x.utc_us / 1000000) % 86400;
    const auto [lat_d, lat_m] = degrees_minutes(x.latitude_deg);
    const auto [lon_d, lon_m] = degrees_minutes(x.longitude_deg);
    std::string b = fmt::format("B{:02}{:02}{:02}{:02}{:05}{}{:03}{:05}{}{}", day_s / 3600, day_s / 60 % 60, day_s % 60,
                                lat_d, lat_m, south_or_west(x.latitude_deg, lat_d, lat_m) ? 'S' : 'N', lon_d, lon_m,
                                south_or_west(x.longitude_deg, lon_d, lon_m) ? 'W' : 'E',
                                x.valid_3d ? 'A' : 'V');
    b += field(std::lround(x.pressure_altitude_m), 5, "pressure altitude");
    b += field(std::lround(x.gnss_altitude_m), 5, "GNSS altitude");
    for (const auto& e : f.extensions) {
      const auto it = x.extensions.find(e.code);
      if (it == x.extensions.end()) throw std::invalid_argument("IGC fix without its " + e.code + " extension");
      b += field(it->second, e.last - e.first + 1, e.code);
    }
    out += b + "\r\n";
  }
  return out;
}

}  // namespace updraft::flightlog
