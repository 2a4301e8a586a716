// libFuzzer: the IGC writer, then the reader, on flights made from the input as the
// simulator makes them (a date, a glider type, fixes one to 600 s apart that may cross
// midnight, LX extensions or none). Properties: the reader gives back the written flight
// (times to the second, positions to the 0.001 minute the record holds, altitudes to the
// metre, extensions and validity exactly), and writing what it read gives the same text.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "flightlog/igc.h"
#include "flightlog/igc_writer.h"

namespace {

namespace fl = updraft::flightlog;

[[noreturn]] void broken(const char* what, std::size_t fix) {
  std::fprintf(stderr, "igc_round_trip_fuzz: property broken at fix %zu: %s\n", fix, what);
  std::abort();
}

fl::Flight flight_of(FuzzedDataProvider& in) {
  static const char* const kTypes[] = {"Discus 2b", "ASW 27", "Ozone Rush 5", "Moyes Litespeed", ""};
  fl::Flight f;
  f.day = in.ConsumeIntegralInRange(1, 28);
  f.month = in.ConsumeIntegralInRange(1, 12);
  f.year = in.ConsumeIntegralInRange(2000, 2079);  // the reader reads YY below 80 as 20YY
  f.glider_type = kTypes[in.ConsumeIntegralInRange<std::size_t>(0, 4)];
  f.competition_id = in.ConsumeBool() ? "UP" : "";
  if (in.ConsumeBool()) f.extensions = fl::lx_extensions(in.ConsumeBool());
  std::int64_t t_s = in.ConsumeIntegralInRange<std::int64_t>(0, 86399);
  const std::size_t n = in.ConsumeIntegralInRange<std::size_t>(1, 200);
  for (std::size_t i = 0; i < n && in.remaining_bytes() > 0; ++i) {
    fl::Fix x;
    t_s += i == 0 ? 0 : in.ConsumeIntegralInRange<std::int64_t>(1, 600);
    x.utc_us = t_s * 1000000;
    x.latitude_deg = in.ConsumeFloatingPointInRange(-90.0, 90.0);
    x.longitude_deg = in.ConsumeFloatingPointInRange(-180.0, 180.0);
    x.valid_3d = in.ConsumeBool();
    x.pressure_altitude_m = in.ConsumeFloatingPointInRange(-9999.0, 99999.0);
    x.gnss_altitude_m = in.ConsumeFloatingPointInRange(-9999.0, 99999.0);
    for (const auto& e : f.extensions) {
      const long widest = e.last - e.first + 1 == 3 ? 999 : 99999;
      x.extensions[e.code] = in.ConsumeIntegralInRange<long>(e.code == "VAT" ? -9999 : 0, widest);
    }
    f.fixes.push_back(x);
  }
  return f;
}

bool near(double a, double b, double tolerance) { return std::abs(a - b) <= tolerance; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const fl::Flight f = flight_of(in);
  if (f.fixes.empty()) return 0;  // the input ran out first; a log without fixes is refused, rightly
  const std::string text = fl::igc_text(f);
  const fl::Flight back = fl::parse_igc(text, "round-trip.igc");  // an InputError here is a finding too
  if (back.day != f.day || back.month != f.month || back.year != f.year) broken("the date", 0);
  if (back.glider_type != f.glider_type || back.competition_id != f.competition_id) broken("the headers", 0);
  if (back.extensions.size() != f.extensions.size()) broken("the I record", 0);
  if (back.fixes.size() != f.fixes.size()) broken("the number of fixes", back.fixes.size());
  const double half_step_deg = 0.5 / 60000.0 + 1e-9;  // half of 0.001 minute
  for (std::size_t i = 0; i < f.fixes.size(); ++i) {
    const fl::Fix& a = f.fixes[i];
    const fl::Fix& b = back.fixes[i];
    if (i == 0 ? (b.utc_us / 1000000) % 86400 != a.utc_us / 1000000 % 86400
               : b.utc_us - back.fixes[0].utc_us != a.utc_us - f.fixes[0].utc_us)
      broken("the time", i);
    if (!near(a.latitude_deg, b.latitude_deg, half_step_deg) || !near(a.longitude_deg, b.longitude_deg, half_step_deg))
      broken("the position", i);
    if (!near(a.pressure_altitude_m, b.pressure_altitude_m, 0.5) || !near(a.gnss_altitude_m, b.gnss_altitude_m, 0.5))
      broken("an altitude", i);
    if (a.valid_3d != b.valid_3d) broken("the validity", i);
    if (a.extensions != b.extensions) broken("an extension", i);
  }
  if (fl::igc_text(back) != text) broken("writing what was read gives other text", 0);
  return 0;
}
