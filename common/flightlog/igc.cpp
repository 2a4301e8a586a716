#include "flightlog/igc.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <limits>
#include <sstream>

#include "util/error.h"
#include "util/text_file.h"
#include "util/units.h"

namespace updraft::flightlog {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::int64_t kDay_us = 86400LL * 1000000LL;

class LineReader {
 public:
  LineReader(const std::string& name, int line, const std::string& text) : name_(name), line_(line), text_(text) {}

  [[noreturn]] void fail(const std::string& why) const { throw InputError(fmt::format("{}:{}: {}", name_, line_, why)); }

  /// Digits at 1-based bytes [first, first + count): a number, or an error naming `field`.
  long digits(unsigned first, unsigned count, const char* field) const {
    if (text_.size() < first - 1 + count) fail(fmt::format("{} (bytes {}-{}) missing: record has {} bytes", field, first, first + count - 1, text_.size()));
    // 18 digits always fit a long; a wider field is no number this reader could hold.
    if (count > 18) fail(fmt::format("{} (bytes {}-{}): {} digits, more than the 18 a number here may have", field, first, first + count - 1, count));
    long v = 0;
    for (unsigned i = 0; i < count; ++i) {
      const char c = text_[first - 1 + i];
      if (c < '0' || c > '9') fail(fmt::format("{}: '{}' is not a digit (byte {})", field, c, first + i));
      v = v * 10 + (c - '0');
    }
    return v;
  }

  /// A signed value in [first, last]: digits, with an optional leading '-'.
  long signed_field(unsigned first, unsigned last, const std::string& field) const {
    if (text_.size() < last) fail(fmt::format("{} (bytes {}-{}) missing: record has {} bytes", field, first, last, text_.size()));
    const bool negative = text_[first - 1] == '-';
    const unsigned start = negative ? first + 1 : first;
    if (start > last) fail(fmt::format("{}: no digits", field));
    const long v = digits(start, last - start + 1, field.c_str());
    return negative ? -v : v;
  }

  int line() const { return line_; }

  char at(unsigned byte, const char* field) const {
    if (text_.size() < byte) fail(fmt::format("{} (byte {}) missing", field, byte));
    return text_[byte - 1];
  }

 private:
  const std::string& name_;
  int line_;
  const std::string& text_;
};

/// What an H record says after its long name and colon ("HFGTYGLIDERTYPE: ASK 21"), or after
/// its three-letter code where it has no colon; without the spaces around it.
std::string header_value(const std::string& s) {
  const auto colon = s.find(':');
  std::string v = colon == std::string::npos ? s.substr(5) : s.substr(colon + 1);
  const auto first = v.find_first_not_of(" \t");
  if (first == std::string::npos) return "";
  return v.substr(first, v.find_last_not_of(" \t") - first + 1);
}

void parse_date(Flight& f, const std::string& s, const LineReader& r) {
  // "HFDTE020911" (2.x) or "HFDTEDATE:020911,01" (newer recorders).
  std::string rest = s.substr(5);
  if (rest.rfind("DATE:", 0) == 0) rest = rest.substr(5);
  if (rest.size() < 6) r.fail("HFDTE: the date needs DDMMYY");
  for (int i = 0; i < 6; ++i)
    if (rest[static_cast<std::size_t>(i)] < '0' || rest[static_cast<std::size_t>(i)] > '9') r.fail(fmt::format("HFDTE: '{}' is not DDMMYY", rest.substr(0, 6)));
  f.day = std::stoi(rest.substr(0, 2));
  f.month = std::stoi(rest.substr(2, 2));
  const int yy = std::stoi(rest.substr(4, 2));
  f.year = yy < 80 ? 2000 + yy : 1900 + yy;
  if (f.day < 1 || f.day > 31 || f.month < 1 || f.month > 12) r.fail(fmt::format("HFDTE: '{}' is no date (DDMMYY)", rest.substr(0, 6)));
}

void parse_extensions(Flight& f, const std::string& s, const LineReader& r) {
  const long n = r.digits(2, 2, "I record count");
  if (s.size() < 3 + 7 * static_cast<std::size_t>(n)) r.fail(fmt::format("I record declares {} extensions but has {} bytes, needs {}", n, s.size(), 3 + 7 * n));
  for (long i = 0; i < n; ++i) {
    const unsigned at = 4 + 7 * static_cast<unsigned>(i);
    Extension e;
    e.first = static_cast<unsigned>(r.digits(at, 2, "I record start byte"));
    e.last = static_cast<unsigned>(r.digits(at + 2, 2, "I record finish byte"));
    e.code = s.substr(at + 3, 3);
    if (e.first < 36 || e.last < e.first) r.fail(fmt::format("I record: {} at bytes {}-{}; extensions start at byte 36 and end after they start", e.code, e.first, e.last));
    f.extensions.push_back(e);
  }
}

Fix parse_fix(const Flight& f, const std::string& s, const LineReader& r, std::map<std::string, Unreadable>& unreadable) {
  if (s.size() < 35) r.fail(fmt::format("B record has {} bytes, needs at least 35", s.size()));
  Fix x;
  const long hh = r.digits(2, 2, "hours"), mm = r.digits(4, 2, "minutes"), ss = r.digits(6, 2, "seconds");
  if (hh > 23 || mm > 59 || ss > 59) r.fail(fmt::format("time {:02}{:02}{:02} is not HHMMSS", hh, mm, ss));
  const long lat_d = r.digits(8, 2, "latitude degrees"), lat_mm = r.digits(10, 5, "latitude minutes");
  const char ns = r.at(15, "latitude N/S");
  const long lon_d = r.digits(16, 3, "longitude degrees"), lon_mm = r.digits(19, 5, "longitude minutes");
  const char ew = r.at(24, "longitude E/W");
  if (ns != 'N' && ns != 'S') r.fail(fmt::format("latitude hemisphere '{}' is neither N nor S", ns));
  if (ew != 'E' && ew != 'W') r.fail(fmt::format("longitude hemisphere '{}' is neither E nor W", ew));
  x.latitude_deg = (lat_d + lat_mm / 60000.0) * (ns == 'S' ? -1 : 1);
  x.longitude_deg = (lon_d + lon_mm / 60000.0) * (ew == 'W' ? -1 : 1);
  if (lat_mm >= 60000 || lon_mm >= 60000 || std::abs(x.latitude_deg) > 90.0 || std::abs(x.longitude_deg) > 180.0)
    r.fail(fmt::format("position {:.5f}, {:.5f} deg is off the globe", x.latitude_deg, x.longitude_deg));
  const char validity = r.at(25, "fix validity");
  if (validity != 'A' && validity != 'V') r.fail(fmt::format("fix validity '{}' is neither A nor V", validity));
  x.valid_3d = validity == 'A';
  x.pressure_altitude_m = static_cast<double>(r.signed_field(26, 30, "pressure altitude"));
  x.gnss_altitude_m = static_cast<double>(r.signed_field(31, 35, "GNSS altitude"));
  // Extensions are kept as written, where they are numbers (some recorders pad with spaces
  // or write letters); a recorder may also omit trailing extensions.
  for (const auto& e : f.extensions) {
    if (s.size() < e.last) continue;
    try {
      x.extensions[e.code] = r.signed_field(e.first, e.last, e.code);
    } catch (const InputError&) {
      auto& u = unreadable[e.code];
      if (u.fixes++ == 0) u.first_line = r.line();
    }
  }
  x.utc_us = (days_from_civil(f.year, f.month, f.day) * 86400LL + hh * 3600 + mm * 60 + ss) * 1000000LL;
  return x;
}

}  // namespace

/// H. Hinnant's algorithm.
std::int64_t days_from_civil(int y, int m, int d) {
  y -= m <= 2;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const unsigned yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * static_cast<unsigned>(m + (m > 2 ? -3 : 9)) + 2) / 5 + static_cast<unsigned>(d) - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<std::int64_t>(doe) - 719468;
}

Flight parse_igc(const std::string& text, const std::string& name) {
  Flight f;
  f.path = name;
  std::istringstream in(text);
  std::string s;
  int line = 0;
  bool have_date = false;
  std::int64_t day_offset_us = 0;
  while (std::getline(in, s)) {
    ++line;
    if (!s.empty() && s.back() == '\r') s.pop_back();
    if (s.empty()) continue;
    const LineReader r(name, line, s);
    if (s.rfind("HFDTE", 0) == 0) {
      parse_date(f, s, r);
      have_date = true;
    } else if (s.size() >= 5 && s[0] == 'H' && s.compare(2, 3, "GTY") == 0) {  // HFGTY, HPGTY, HOGTY
      f.glider_type = header_value(s);
    } else if (s.size() >= 5 && s[0] == 'H' && s.compare(2, 3, "CID") == 0) {
      f.competition_id = header_value(s);
    } else if (s.size() >= 5 && s[0] == 'H' && s.compare(2, 3, "CCL") == 0) {
      f.competition_class = header_value(s);
    } else if (s.size() >= 5 && s[0] == 'H' && s.compare(2, 3, "FTY") == 0) {
      f.recorder = header_value(s);
    } else if (s[0] == 'I') {
      parse_extensions(f, s, r);
    } else if (s[0] == 'B') {
      if (!have_date) r.fail("B record before the date (HFDTE)");
      Fix x = parse_fix(f, s, r, f.unreadable);
      x.line = line;
      x.utc_us += day_offset_us;
      if (!f.fixes.empty() && x.utc_us < f.fixes.back().utc_us - kDay_us / 2) {  // past midnight UTC
        day_offset_us += kDay_us;
        x.utc_us += kDay_us;
      }
      f.fixes.push_back(std::move(x));
    }
  }
  if (f.fixes.empty()) throw InputError(fmt::format("{}: no fixes (B records)", name));
  return f;
}

Flight read_igc(const std::string& path) { return parse_igc(read_text_file(path, "flight log"), path); }

}  // namespace updraft::flightlog
