#pragma once
/// IGC flight logs (FAI, "Technical Specification for IGC-approved GNSS Flight
/// Recorders"): the date (H record HFDTE), the B-record extensions the I record declares,
/// and the fixes (B records). Days that cross midnight UTC are followed: a fix earlier
/// than its predecessor by more than 12 h is on the next day.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace updraft::flightlog {

/// A B-record extension, as the I record declares it: bytes [first, last], 1-based.
struct Extension {
  std::string code;  ///< three letters: "TAS", "VAT", ...
  unsigned first = 0;
  unsigned last = 0;
};

struct Fix {
  std::int64_t utc_us = 0;  ///< microseconds since 1970-01-01 UTC
  double latitude_deg = 0.0;
  double longitude_deg = 0.0;
  bool valid_3d = false;           ///< fix validity 'A' (3D), else 'V'
  double pressure_altitude_m = 0.0;
  double gnss_altitude_m = 0.0;
  std::map<std::string, long> extensions;  ///< raw values by code, as written
  int line = 0;                            ///< in the file, for messages
};

struct Flight {
  std::string path;
  int year = 0, month = 0, day = 0;  ///< HFDTE
  std::string glider_type;           ///< HFGTY, if given
  std::string competition_id;        ///< HFCID, if given
  std::vector<Extension> extensions;
  std::vector<Fix> fixes;
};

/// Reads an IGC file. Throws InputError "file:line: reason" for a malformed record (a B
/// record too short for its declared extensions, a non-digit field, a latitude beyond 90
/// degrees), a B record before the date, or a file without fixes.
Flight read_igc(const std::string& path);
/// The same from text (`name` for messages).
Flight parse_igc(const std::string& text, const std::string& name);

/// The units of the extensions an LX Navigation recorder writes (as in olsztyn.igc):
/// TAS and GSP in km/h x 100 (five digits; km/h for three), TRT in degrees, VAT in
/// m/s x 100; nullopt-like NaN when the fix lacks the extension.
double true_airspeed_m_s(const Flight& f, const Fix& x);
double ground_speed_m_s(const Flight& f, const Fix& x);
double true_track_rad(const Flight& f, const Fix& x);
double te_vario_m_s(const Flight& f, const Fix& x);

}  // namespace updraft::flightlog
