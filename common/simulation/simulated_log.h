#pragma once
/// A simulated flight recorded as a real logger records it, with its truth beside it: the
/// IGC log of `updraft simulate --igc` (B records every 1, 2, 4 or 8 s; pressure and GNSS
/// altitude with a logger's errors; optionally an LX recorder's TAS and TE-vario (VAT)
/// extensions) and the truth file (the true w at each fix, and the thermals with their
/// centres over time).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "simulation/simulate.h"
#include "flightlog/igc.h"

namespace updraft::simulation {

struct LoggerOptions {
  double interval_s = 1.0;                ///< between B records: whole seconds
  bool tas = true;                        ///< LX extensions TAS, GSP, TRT and VAT
  double gnss_altitude_sd_m = 3.0;        ///< GNSS height error, slowly varying (tau 30 s)
  double pressure_altitude_sd_m = 0.5;    ///< baro error, slowly varying (tau 10 s)
  double airspeed_sd_m_s = 0.3;           ///< TAS noise per fix
  double vario_sd_m_s = 0.1;              ///< TE vario noise per fix, after its lag
  double vario_tau_s = 1.0;               ///< the TE vario's own time constant
  /// The aircraft swinging in height as it flies: a paraglider's pendulum under its wing, a
  /// sailplane's phugoid. Its height (baro and GNSS alike) goes up and down by
  /// swing_m_s x period / (2 pi) with this period; a total-energy vario does not see it.
  double swing_m_s = 0.0;
  double swing_period_s = 6.0;
  double origin_latitude_deg = 53.77;     ///< the field's (0, 0) (Olsztyn, where the real log flew)
  double origin_longitude_deg = 20.42;
  int year = 2026, month = 6, day = 21;   ///< take-off date
  int start_hour_utc = 10;
};

/// The flight as the logger recorded it (what read_igc would give from its text).
flightlog::Flight record_igc(const SimulatedFlight& f, const LoggerOptions& options, std::uint64_t seed);

/// The truth of a recorded flight, per fix (the time from the first fix, the true w of the
/// thermals there without the gust, the gust, the position in the field's frame, whether the
/// glider circled) and per thermal (its centre every 60 s over the flight, its strength and
/// radius at the flight's start height), as JSON (file `<log>.truth.json`).
nlohmann::json truth_json(const SimulatedFlight& f, const flightlog::Flight& log, const physics::ThermalField& field,
                          const LoggerOptions& options);

/// The truth file beside an IGC log: `<path without .igc>.truth.json`.
std::string truth_path_of(const std::string& igc_path);

}  // namespace updraft::simulation
