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
  /// Raw values by code, as written (the recorder's own units: see flightlog/units.h); an
  /// extension the fix lacks, or whose bytes are no number, is absent.
  std::map<std::string, long> extensions;
  int line = 0;  ///< in the file, for messages
};

/// B-record extensions that held no number, by code: how many fixes, and the first line.
struct Unreadable {
  std::size_t fixes = 0;
  int first_line = 0;
};

struct Flight {
  std::string path;
  int year = 0, month = 0, day = 0;  ///< HFDTE
  std::string glider_type;           ///< HFGTY, if given
  std::string competition_id;        ///< HFCID, if given
  std::string competition_class;     ///< HFCCL, if given ("Paraglider", "Standard", ...)
  std::string recorder;              ///< HFFTY, if given
  std::vector<Extension> extensions;
  std::vector<Fix> fixes;
  std::map<std::string, Unreadable> unreadable;
};

/// Reads an IGC file. Throws InputError "file:line: reason" for a malformed record (a B
/// record shorter than its fixed fields, a non-digit time, position or altitude, a latitude
/// beyond 90 degrees), a B record before the date, or a file without fixes. An extension
/// that is no number in a fix is left out of it and counted in `unreadable`.
Flight read_igc(const std::string& path);
/// The same from text (`name` for messages).
Flight parse_igc(const std::string& text, const std::string& name);

/// Days from 1970-01-01 to y-m-d (proleptic Gregorian), as the reader counts them for a
/// fix's utc_us: a writer that means its times to read back to the second uses this too.
std::int64_t days_from_civil(int y, int m, int d);

}  // namespace updraft::flightlog
