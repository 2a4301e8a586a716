#include "flightlog/units.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "detection/kinematics.h"
#include "util/median.h"
#include "util/units.h"

namespace updraft::flightlog {

namespace {

struct Candidate {
  double si_per_count;
  const char* name;
};

// Varios: m/s in its decimal fractions. Speeds: km/h or m/s, in theirs (the IGC spec says
// km/h; recorders write hundredths of it, or m/s).
constexpr Candidate kVario[] = {{1.0, "m/s"}, {0.1, "0.1 m/s"}, {0.01, "0.01 m/s"}, {0.001, "0.001 m/s"}};
constexpr Candidate kSpeed[] = {{kmh_to_m_s(1.0), "km/h"}, {kmh_to_m_s(0.1), "0.1 km/h"}, {kmh_to_m_s(0.01), "0.01 km/h"},
                                {1.0, "m/s"},              {0.1, "0.1 m/s"},              {0.01, "0.01 m/s"}};

/// The least fixes a calibration rests on.
constexpr std::size_t kMinSamples = 30;


double correlation(const Pairs& p) {
  const double n = static_cast<double>(p.raw.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < p.raw.size(); ++i) { mx += p.raw[i]; my += p.reference[i]; }
  mx /= n;
  my /= n;
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < p.raw.size(); ++i) {
    sxy += (p.raw[i] - mx) * (p.reference[i] - my);
    sxx += (p.raw[i] - mx) * (p.raw[i] - mx);
    syy += (p.reference[i] - my) * (p.reference[i] - my);
  }
  return sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
}

const char* quantity_name(Quantity q) {
  switch (q) {
    case Quantity::kAirspeed: return "airspeed";
    case Quantity::kGroundSpeed: return "ground speed";
    case Quantity::kVerticalSpeed: return "vertical speed";
    case Quantity::kTrack: return "track";
  }
  return "?";
}

const char* reference_name(Quantity q) {
  switch (q) {
    case Quantity::kAirspeed: return "the airspeed from the positions and the wind";
    case Quantity::kGroundSpeed: return "the ground speed from the positions";
    case Quantity::kVerticalSpeed: return "the altitude's slope";
    case Quantity::kTrack: return "the track from the positions";
  }
  return "?";
}

}  // namespace

bool quantity_of(const std::string& code, Quantity* quantity) {
  if (code == "TAS") *quantity = Quantity::kAirspeed;
  else if (code == "GSP") *quantity = Quantity::kGroundSpeed;
  else if (code == "VAT" || code == "VAR") *quantity = Quantity::kVerticalSpeed;
  else if (code == "TRT") *quantity = Quantity::kTrack;
  else return false;
  return true;
}

ExtensionUnit calibrate(const std::string& code, Quantity quantity, const Pairs& pairs, const std::string& file) {
  ExtensionUnit u;
  u.code = code;
  u.quantity = quantity;
  u.samples = pairs.raw.size();
  const auto dropped = [&](const std::string& why) {
    u.note = fmt::format("{}: {} dropped: {}", file, code, why);
    return u;
  };
  if (u.samples < kMinSamples)
    return dropped(fmt::format("{} fixes to compare it with {}, fewer than the {} needed", u.samples,
                               reference_name(quantity), kMinSamples));
  double k = 0.0;  // the reference per count
  if (quantity == Quantity::kAirspeed) {
    const double raw = median(pairs.raw);
    if (!(raw > 0.0)) return dropped("its median is not above 0");
    k = median(pairs.reference) / raw;
  } else {
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < pairs.raw.size(); ++i) {
      sxy += pairs.raw[i] * pairs.reference[i];
      sxx += pairs.raw[i] * pairs.raw[i];
    }
    if (!(sxx > 0.0)) return dropped("it is 0 in every fix");
    k = sxy / sxx;
  }
  u.correlation = correlation(pairs);
  const bool vario = quantity == Quantity::kVerticalSpeed;
  // How far the fit may be off the unit: a vario's total energy and lag, an airspeed's wind,
  // a ground speed's own noise.
  const double tolerance = vario ? 1.6 : quantity == Quantity::kAirspeed ? 1.45 : 1.25;
  const double min_correlation = vario ? 0.3 : quantity == Quantity::kAirspeed ? 0.0 : 0.5;
  const Candidate* best = nullptr;
  double best_distance = 1e300;
  const auto consider = [&](const auto& table) {
    for (const auto& c : table) {
      const double d = std::abs(std::log(k / c.si_per_count));
      if (d < best_distance) {
        best_distance = d;
        best = &c;
      }
    }
  };
  if (vario) consider(kVario);
  else consider(kSpeed);
  if (!(k > 0.0) || !best || best_distance > std::log(tolerance))
    return dropped(fmt::format("{} is {:.4g} m/s per count of it (r {:.2f}), which fits no {} unit within a factor {:.2f}",
                               reference_name(quantity), k, u.correlation, quantity_name(quantity), tolerance));
  if (u.correlation < min_correlation)
    return dropped(fmt::format("it follows {} too loosely (r {:.2f}, at least {:.1f} needed)", reference_name(quantity),
                               u.correlation, min_correlation));
  u.used = true;
  u.si_per_count = best->si_per_count;
  u.unit = best->name;
  u.fit = k / best->si_per_count;
  u.note = fmt::format("{} read in {}: {} is {:.2f} times it (r {:.2f}, {} fixes)", code, u.unit, reference_name(quantity),
                       u.fit, u.correlation, u.samples);
  return u;
}

ExtensionUnit calibrate_track(const std::string& code, const Pairs& pairs, const std::string& file) {
  ExtensionUnit u;
  u.code = code;
  u.quantity = Quantity::kTrack;
  u.samples = pairs.raw.size();
  if (u.samples < kMinSamples) {
    u.note = fmt::format("{}: {} dropped: {} fixes to compare it with the track from the positions, fewer than the {} needed",
                         file, code, u.samples, kMinSamples);
    return u;
  }
  std::vector<double> off;
  for (std::size_t i = 0; i < pairs.raw.size(); ++i)
    off.push_back(std::abs(detection::wrap_pi(deg_to_rad(pairs.raw[i]) - pairs.reference[i])));
  const double m = median(off);
  if (m > deg_to_rad(15.0)) {
    u.note = fmt::format("{}: {} dropped: read in degrees it is off the track from the positions by {:.0f} deg in the median "
                         "(15 deg allowed)", file, code, rad_to_deg(m));
    return u;
  }
  u.used = true;
  u.si_per_count = deg_to_rad(1.0);
  u.unit = "deg";
  u.fit = 1.0;
  u.note = fmt::format("{} read in degrees: {:.0f} deg from the track from the positions in the median ({} fixes)", code,
                       rad_to_deg(m), u.samples);
  return u;
}

}  // namespace updraft::flightlog
