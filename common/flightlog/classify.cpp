#include "flightlog/classify.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <regex>
#include <set>

#include "learning/metrics.h"
#include "util/units.h"

namespace updraft::flightlog {

namespace {

using detection::AircraftClass;

/// Lower-case words of letters and digits ("SWING Sphera RS" -> swing, sphera, rs).
std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out;
  std::string w;
  for (const char ch : text + " ") {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c)) {
      w += static_cast<char>(std::tolower(c));
    } else if (!w.empty()) {
      out.push_back(w);
      w.clear();
    }
  }
  return out;
}

struct Names {
  AircraftClass aircraft_class;
  const char* what;                    ///< "a paraglider maker or model"
  std::set<std::string> words;         ///< one word each
  std::vector<std::string> phrases;    ///< several, in order ("triple seven")
  std::regex pattern;                  ///< a word like "asw27", "ls8", "dg800"
};

const std::vector<Names>& glider_names() {
  // Makers and well-known models; a hang-glider maker wins over a model name it shares with a
  // sailplane (the Aeros Discus is a hang glider), so hang gliders are looked at first.
  static const std::vector<Names> kNames = {
      {AircraftClass::kHangGlider, "a hang-glider maker or model",
       {"moyes", "aeros", "airborne", "seedwings", "litespeed", "laminar", "atos", "exxtacy", "t2c", "hanggliding",
        "deltaplane"},
       {"wills wing", "north wing", "hang glider"},
       std::regex("^$")},
      {AircraftClass::kParaglider, "a paraglider maker or model",
       {"ozone", "gin", "niviuk", "swing", "advance", "nova", "skywalk", "macpara", "dudek", "axis", "bgd", "supair",
        "uturn", "airdesign", "phi", "prodesign", "gradient", "firebird", "apco", "nervures", "skyman", "aircross",
        "windtech", "zeno", "enzo", "boomerang", "artik", "mentor", "alpina", "iota", "mantra", "eden", "sphera",
        "paraglider", "parapente", "gleitschirm"},
       {"mac para", "triple seven", "sup air", "u turn", "air design", "pro design"},
       std::regex("^$")},
      {AircraftClass::kSailplane, "a sailplane maker or model",
       {"discus", "ventus", "nimbus", "duo", "arcus", "quintus", "janus", "cirrus", "astir", "libelle", "hornet",
        "kestrel", "mosquito", "pegase", "antares", "taurus", "diana", "jantar", "puchacz", "bocian", "perkoz",
        "jonker", "schempp", "hirth", "schleicher", "glasflugel", "stemme", "grob", "sailplane", "segelflugzeug"},
       {"rolladen schneider"},
       std::regex("^(asw|ask|asg|ash|ls|dg|js|ka|lak|szd)[0-9]*$")},
  };
  return kNames;
}

/// A competition class that names one.
std::optional<AircraftClass> class_of_competition(const std::string& text) {
  const auto w = words(text);
  const auto has = [&](const char* s) { return std::find(w.begin(), w.end(), s) != w.end(); };
  if (has("paraglider") || has("paragliding") || has("parapente") || has("pg")) return AircraftClass::kParaglider;
  if (has("hang") || has("hg") || has("deltaplane") || has("flex") || has("rigid")) return AircraftClass::kHangGlider;
  for (const char* s : {"standard", "club", "open", "15m", "18m", "20m", "two", "double", "world", "sailplane"})
    if (has(s)) return AircraftClass::kSailplane;
  return std::nullopt;
}

std::optional<std::pair<AircraftClass, std::string>> class_of_type(const std::string& text) {
  const auto w = words(text);
  std::string joined;
  for (const auto& s : w) joined += " " + s;
  joined += " ";
  for (const auto& n : glider_names()) {
    for (const auto& s : w)
      if (n.words.count(s) || std::regex_match(s, n.pattern)) return std::make_pair(n.aircraft_class, fmt::format("'{}' ({})", s, n.what));
    for (const auto& p : n.phrases)
      if (joined.find(" " + p + " ") != std::string::npos) return std::make_pair(n.aircraft_class, fmt::format("'{}' ({})", p, n.what));
  }
  return std::nullopt;
}

double percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return learning::percentile_sorted(v, p);
}

}  // namespace

std::optional<ClassGuess> class_from_header(const Flight& flight) {
  if (const auto c = class_of_competition(flight.competition_class)) {
    return ClassGuess{*c, true, fmt::format("{}: the competition class (HFCCL) is '{}'", detection::aircraft_class_name(*c),
                                            flight.competition_class)};
  }
  if (const auto t = class_of_type(flight.glider_type)) {
    return ClassGuess{t->first, true, fmt::format("{}: the glider type (HFGTY) '{}' names {}", detection::aircraft_class_name(t->first),
                                                  flight.glider_type, t->second)};
  }
  return std::nullopt;
}

ClassGuess class_from_speeds(const std::vector<double>& circling, const std::vector<double>& straight) {
  ClassGuess g;
  const auto name = [](AircraftClass c) { return detection::aircraft_class_name(c); };
  const double p90 = straight.empty() ? 0.0 : percentile(straight, 90.0);
  const double p50 = straight.empty() ? 0.0 : percentile(straight, 50.0);
  if (circling.size() >= 3) {
    const double c = percentile(circling, 50.0);
    if (c < kmh_to_m_s(45.0) && (straight.empty() || p90 < kmh_to_m_s(58.0))) g.aircraft_class = AircraftClass::kParaglider;
    else if (c >= kmh_to_m_s(61.0)) g.aircraft_class = AircraftClass::kSailplane;
    else g.aircraft_class = AircraftClass::kHangGlider;
    g.reason = fmt::format("{}: it circled at {:.0f} km/h airspeed in the median of {} circles (wind taken out) and flew "
                           "straight at {:.0f} km/h nine times in ten (a paraglider circles below 45 km/h and glides below "
                           "58 km/h, a sailplane circles above 61 km/h)",
                           name(g.aircraft_class), m_s_to_kmh(c), circling.size(), m_s_to_kmh(p90));
    return g;
  }
  // Too few circles to know the airspeed: the straight flight's median speed, wind and all.
  if (straight.empty()) {
    g.reason = "sailplane: nothing in the header names the class, and the log has too little flight to tell (assumed)";
    return g;
  }
  g.aircraft_class = p50 < kmh_to_m_s(45.0) ? AircraftClass::kParaglider
                     : p50 < kmh_to_m_s(70.0) ? AircraftClass::kHangGlider : AircraftClass::kSailplane;
  g.reason = fmt::format("{}: fewer than 3 circles to take the wind out, and it flew straight at {:.0f} km/h in the median "
                         "(a paraglider below 45 km/h, a hang glider below 70 km/h)", name(g.aircraft_class), m_s_to_kmh(p50));
  return g;
}

}  // namespace updraft::flightlog
