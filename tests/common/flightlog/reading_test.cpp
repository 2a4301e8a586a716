// A log read as its recorder wrote it (flightlog/reading.h): heights, units, bad fixes, wind,
// class and polar, on logs made here with a known answer and on real recorders' logs.
#include "flightlog/reading.h"
#include "flightlog/yardstick.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <map>

#include <fmt/format.h>

#include "flightlog/igc_writer.h"
#include "physics/geo.h"
#include "util/error.h"
#include "util/units.h"

using namespace updraft;
using namespace updraft::flightlog;
using ::testing::HasSubstr;

namespace {

/// A paraglider's flight with a known answer, fix by fix at `interval_s`: straight north for
/// 3 min gliding at 10.5 m/s airspeed and 1.2 m/s of sink, 8 right turns of 15 s climbing
/// 1.5 m/s, then straight east for 3 min; all drifting in a wind of (3, 1) m/s east, north.
struct Made {
  double wind_east_m_s = 3.0, wind_north_m_s = 1.0;
  double interval_s = 1.0;
  std::function<void(Fix&, double climb_m_s, double airspeed_m_s, double ground_m_s, std::size_t k)> extras;
  std::string glider_type;
  std::vector<Extension> declared;  ///< the extensions `extras` fills
  Flight flight() const {
    const physics::LocalFrame frame{46.0, 7.0};
    Flight f;
    f.path = "made.igc";
    f.year = 2024, f.month = 6, f.day = 1;
    f.glider_type = glider_type;
    f.extensions = declared;
    double x = 0, y = 0, z = 1500, t = 0;
    std::size_t k = 0;
    const auto fix = [&](double climb, double airspeed, double ge, double gn) {
      Fix x_;
      x_.utc_us = (19875LL * 86400 + 11 * 3600) * 1000000LL + std::llround(t * 1e6);
      x_.latitude_deg = frame.latitude_deg(y);
      x_.longitude_deg = frame.longitude_deg(x);
      x_.valid_3d = true;
      x_.pressure_altitude_m = std::round(z);
      x_.gnss_altitude_m = std::round(z + 40.0);
      if (extras) extras(x_, climb, airspeed, std::hypot(ge, gn), k);
      x_.line = static_cast<int>(++k);
      f.fixes.push_back(x_);
    };
    const auto fly = [&](double seconds, double airspeed, double climb, const std::function<double(double)>& heading) {
      for (double s = 0; s < seconds; s += interval_s) {
        const double h = heading(s);
        const double ge = airspeed * std::sin(h) + wind_east_m_s, gn = airspeed * std::cos(h) + wind_north_m_s;
        fix(climb, airspeed, ge, gn);
        x += ge * interval_s;
        y += gn * interval_s;
        z += climb * interval_s;
        t += interval_s;
      }
    };
    fly(180, 10.5, -1.2, [](double) { return 0.0; });
    fly(120, 9.2, 1.5, [](double s) { return 2.0 * M_PI * s / 15.0; });
    fly(180, 10.5, -1.2, [](double) { return M_PI / 2; });
    return parse_igc(igc_text(f), "made.igc");  // as a recorder writes it: 0.001' and whole metres
  }
};

std::string all_notes(const FlightReading& r) {
  std::string s;
  for (const auto& n : r.track.notes) s += n + "\n";
  return s;
}

const ExtensionUnit& unit_of(const FlightReading& r, const std::string& code) {
  for (const auto& u : r.extensions)
    if (u.code == code) return u;
  throw std::runtime_error("no " + code);
}

std::string message_of(const Flight& f) {
  try {
    read_flight(f);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Units, AVarioIsReadInTheUnitItsCountsFollowTheAltitudeIn) {
  // GIVEN a vario whose counts are ten times the altitude's slope, then a hundred times
  Pairs tenths, hundredths, unrelated;
  for (int i = 0; i < 200; ++i) {
    const double climb = std::sin(i * 0.1) * 2.0 + 0.1 * std::cos(i * 1.7);
    tenths.raw.push_back(std::round(climb * 10));
    tenths.reference.push_back(climb);
    hundredths.raw.push_back(std::round(climb * 100));
    hundredths.reference.push_back(climb);
    unrelated.raw.push_back(std::round(std::cos(i * 0.37) * 50));
    unrelated.reference.push_back(climb);
  }
  // THEN each is read in its own unit, whatever its code says
  EXPECT_EQ(calibrate("VAT", Quantity::kVerticalSpeed, tenths, "t.igc").unit, "0.1 m/s");
  EXPECT_NEAR(calibrate("VAT", Quantity::kVerticalSpeed, tenths, "t.igc").fit, 1.0, 0.02);
  EXPECT_EQ(calibrate("VAT", Quantity::kVerticalSpeed, hundredths, "t.igc").unit, "0.01 m/s");
  // and one that follows nothing is dropped, with a note naming the file and the code
  const auto u = calibrate("VAR", Quantity::kVerticalSpeed, unrelated, "t.igc");
  EXPECT_FALSE(u.used);
  EXPECT_THAT(u.note, HasSubstr("t.igc: VAR dropped:"));
  // and too few fixes to tell is dropped too
  Pairs few;
  few.raw = {1, 2, 3};
  few.reference = {0.1, 0.2, 0.3};
  EXPECT_THAT(calibrate("VAT", Quantity::kVerticalSpeed, few, "t.igc").note, HasSubstr("fewer than the 30 needed"));
}

TEST(Units, ASpeedIsReadInKmhOrItsHundredthsOrMs) {
  Pairs kmh, hundredths, ms;
  for (int i = 0; i < 100; ++i) {
    const double v = 9.0 + 3.0 * std::sin(i * 0.2);
    kmh.raw.push_back(std::round(v * 3.6));
    kmh.reference.push_back(v);
    hundredths.raw.push_back(std::round(v * 360));
    hundredths.reference.push_back(v);
    ms.raw.push_back(std::round(v));
    ms.reference.push_back(v);
  }
  EXPECT_EQ(calibrate("GSP", Quantity::kGroundSpeed, kmh, "t.igc").unit, "km/h");
  EXPECT_EQ(calibrate("GSP", Quantity::kGroundSpeed, hundredths, "t.igc").unit, "0.01 km/h");
  EXPECT_EQ(calibrate("TAS", Quantity::kAirspeed, ms, "t.igc").unit, "m/s");
}

TEST(Wind, TheCirclesOfAFlightInWindGiveTheWindAndTheAirspeed) {
  for (const double interval : {1.0, 2.0, 4.0}) {
    // GIVEN the made flight at this fix interval
    Made m;
    m.interval_s = interval;
    const auto r = read_flight(m.flight());
    // THEN its circles give the wind within 0.3 m/s and the circling airspeed within 0.5 m/s
    ASSERT_GE(r.wind.circles().size(), 2u) << interval;
    const auto w = r.wind.overall();
    EXPECT_NEAR(w.east_m_s, 3.0, 0.3) << interval;
    EXPECT_NEAR(w.north_m_s, 1.0, 0.3) << interval;
    // (The made glider flies straight between its fixes: its chords are as fast as it is.)
    for (const auto& c : r.wind.circles()) EXPECT_NEAR(c.airspeed_m_s, 9.2, 0.4) << interval;
    // and the observations carry it, and the airspeed with it taken out (not the ground speed)
    const auto& o = r.track.observations;
    ASSERT_GT(o.size(), 400 / interval);
    EXPECT_NEAR(o[20].wind_east_m_s, 3.0, 0.3);
    EXPECT_NEAR(o[20].m.airspeed_m_s, 10.5, 1.0) << "heading north in a 3 m/s crosswind: ground speed "
                                                 << o[20].m.ground_speed_m_s;
    EXPECT_THAT(all_notes(r), HasSubstr("wind: before the first circle"));
  }
}

TEST(Wind, AFlightWithoutCirclesHasNoWindAndSaysSo) {
  Made m;
  Flight f = m.flight();
  f.fixes.resize(170);  // the first glide only
  const auto r = read_flight(f);
  EXPECT_TRUE(r.wind.circles().empty());
  EXPECT_TRUE(std::isnan(r.track.observations[10].wind_east_m_s));
  EXPECT_THAT(all_notes(r), HasSubstr("no TAS and no circle to find the wind from: the ground speed stands in"));
  EXPECT_THAT(all_notes(r), HasSubstr("so no airspeed to sort the glides by"));
}

TEST(Heights, APhoneWithoutABarometerIsReadByItsGnssAltitude) {
  // GIVEN the made flight with pressure altitude 00000 in every fix
  Made m;
  m.extras = [](Fix& x, double, double, double, std::size_t) { x.pressure_altitude_m = 0.0; };
  const auto r = read_flight(m.flight());
  // THEN the GNSS altitude is the height, the report says why, and the climb is there
  EXPECT_EQ(r.altitude, AltitudeSource::kGnss);
  EXPECT_THAT(all_notes(r), HasSubstr("height: the GNSS altitude, since the pressure altitude is 0 in"));
  const auto climbs = find_climbs(r.track);
  ASSERT_EQ(climbs.size(), 1u);
  // (The circling found runs from the turns to up to 30 s into the glides either side.)
  EXPECT_GT(climbs[0].gain_m, 1.5 * 120 - 1.2 * 60 - 5);
  EXPECT_LT(climbs[0].gain_m, 1.5 * 120 + 5);
  EXPECT_NEAR(r.track.observations[5].z_m, 1500 + 40 - 1.2 * 6, 2.0);
}

TEST(Heights, AFrozenBarometerIsNotReadEither) {
  Made m;
  m.extras = [](Fix& x, double, double, double, std::size_t) { x.pressure_altitude_m = 1234.0; };
  const auto r = read_flight(m.flight());
  EXPECT_EQ(r.altitude, AltitudeSource::kGnss);
  EXPECT_THAT(all_notes(r), HasSubstr("frozen"));
}

TEST(Heights, ALogWithNoHeightAtAllIsRefusedNamingTheFile) {
  Made m;
  m.extras = [](Fix& x, double, double, double, std::size_t) { x.pressure_altitude_m = x.gnss_altitude_m = 0.0; };
  EXPECT_THAT(message_of(m.flight()), HasSubstr("made.igc: no height: the pressure altitude is 0 in 480 of 480 fixes"));
}

TEST(Heights, AZeroPressureInAFewFixesLeavesThoseFixesOut) {
  Made m;
  m.extras = [](Fix& x, double, double, double, std::size_t k) {
    if (k == 50 || k == 51) x.pressure_altitude_m = 0.0;
  };
  const auto f = m.flight();
  const auto r = read_flight(f);
  EXPECT_EQ(r.altitude, AltitudeSource::kPressure);
  EXPECT_THAT(all_notes(r), HasSubstr(fmt::format("made.igc:{}: pressure altitude 0 here: 2 such fixes left out", f.fixes[50].line)));
  for (const auto& o : r.track.observations) ASSERT_GT(o.z_m, 1000.0);
}

TEST(BadFixes, TimeRunningBackwardsIsLeftOutWithTheRecordNamedAndRefusedWhenItIsMostOfTheLog) {
  Made m;
  Flight f = m.flight();
  f.fixes[100].utc_us -= 50 * 1000000LL;  // a fix 50 s before its predecessor
  const auto r = read_flight(f);
  EXPECT_THAT(all_notes(r), HasSubstr(fmt::format("made.igc:{}: time runs backwards here: 1 fixes earlier than the one before "
                                                  "left out", f.fixes[100].line)));
  std::reverse(f.fixes.begin(), f.fixes.end());
  EXPECT_THAT(message_of(f), HasSubstr("time runs backwards in"));
}

TEST(BadFixes, AFixThatJumpsAwayAndBackIsLeftOut) {
  Made m;
  Flight f = m.flight();
  f.fixes[60].latitude_deg += 0.01;  // 1.1 km north for one second
  f.fixes[300].pressure_altitude_m += 300;
  const auto r = read_flight(f);
  EXPECT_THAT(all_notes(r), HasSubstr(fmt::format("made.igc:{}: a fix jumping away and back", f.fixes[60].line)));
  EXPECT_THAT(all_notes(r), HasSubstr("2 such fixes left out"));
  for (const auto& o : r.track.observations) ASSERT_LT(o.m.ground_speed_m_s, 30.0);
}

TEST(Extensions, ASyrideVatInTenthsAndAnLxTasInHundredthsOfAKmhAreReadInTheirUnits) {
  // GIVEN a 4-byte VAT in tenths (Syride) and a 5-byte TAS in hundredths of a km/h (LX)
  Made m;
  m.declared = {{"VAT", 36, 39}, {"TAS", 40, 44}};
  m.extras = [](Fix& x, double climb, double airspeed, double, std::size_t) {
    x.extensions["VAT"] = std::lround(climb * 10);
    x.extensions["TAS"] = std::lround(airspeed * 360);
  };
  const auto r = read_flight(m.flight());
  // THEN each is read in its unit, and the observations carry the logged climb and airspeed
  EXPECT_EQ(unit_of(r, "VAT").unit, "0.1 m/s") << unit_of(r, "VAT").note;
  EXPECT_EQ(unit_of(r, "TAS").unit, "0.01 km/h") << unit_of(r, "TAS").note;
  EXPECT_NEAR(r.track.observations[30].m.vertical_speed_m_s, -1.2, 1e-9);
  EXPECT_NEAR(r.track.observations[30].m.airspeed_m_s, 10.5, 0.01);
  EXPECT_TRUE(r.track.observations[30].te_compensated);
}

TEST(Extensions, AnExtensionThatFitsNoUnitIsDroppedWithANoteAndTheFixesStandIn) {
  Made m;
  m.declared = {{"VAT", 36, 39}};
  m.extras = [](Fix& x, double, double, double, std::size_t k) { x.extensions["VAT"] = static_cast<long>((k * 37) % 200) - 100; };
  const auto r = read_flight(m.flight());
  EXPECT_FALSE(unit_of(r, "VAT").used);
  EXPECT_THAT(all_notes(r), HasSubstr("made.igc: VAT dropped:"));
  EXPECT_THAT(all_notes(r), HasSubstr("climb: no vario (VAT, VAR): the pressure altitude's slope"));
  EXPECT_NEAR(r.track.observations[30].m.vertical_speed_m_s, -1.2, 0.6);
}

TEST(Classify, TheHeaderNamesTheClassWhereItKnowsTheName) {
  const auto of = [](const std::string& type, const std::string& cls = "") {
    Flight f;
    f.glider_type = type;
    f.competition_class = cls;
    const auto g = class_from_header(f);
    return g ? std::string(detection::aircraft_class_name(g->aircraft_class)) : std::string("none");
  };
  EXPECT_EQ(of("OZONE Zeno"), "paraglider");
  EXPECT_EQ(of("Mac Eden 7"), "paraglider");
  EXPECT_EQ(of("TRIPLE SEVEN KING"), "paraglider");
  EXPECT_EQ(of("GIN GLIDERS Boomerang 11"), "paraglider");
  EXPECT_EQ(of("Aeros Discus 14"), "hang-glider");
  EXPECT_EQ(of("Wills Wing T2C 144"), "hang-glider");
  EXPECT_EQ(of("Discus 2b"), "sailplane");
  EXPECT_EQ(of("ASW27"), "sailplane");
  EXPECT_EQ(of("LS 8-18"), "sailplane");
  EXPECT_EQ(of("", "Paraglider"), "paraglider");
  EXPECT_EQ(of("", "Standard"), "sailplane");
  for (const char* unknown : {"", "NKN", "not set", "test_glider", "-"}) EXPECT_EQ(of(unknown), "none") << unknown;
}

TEST(Classify, TheSpeedsFlownTellTheClassWhenTheHeaderDoesNot) {
  using detection::AircraftClass;
  const std::vector<double> pg_circles(10, 9.5), pg_straight(100, 11.0);
  const std::vector<double> sp_circles(10, 25.0), sp_straight(100, 35.0);
  const std::vector<double> hg_circles(10, 13.5), hg_straight(100, 17.0);
  EXPECT_EQ(class_from_speeds(pg_circles, pg_straight).aircraft_class, AircraftClass::kParaglider);
  EXPECT_EQ(class_from_speeds(sp_circles, sp_straight).aircraft_class, AircraftClass::kSailplane);
  EXPECT_EQ(class_from_speeds(hg_circles, hg_straight).aircraft_class, AircraftClass::kHangGlider);
  EXPECT_THAT(class_from_speeds(pg_circles, pg_straight).reason, HasSubstr("circled at 34 km/h airspeed"));
  // The made paraglider names no type: its own speeds say what it is.
  const auto r = read_flight(Made{}.flight());
  EXPECT_EQ(r.aircraft.aircraft_class, AircraftClass::kParaglider);
  EXPECT_FALSE(r.aircraft.from_header);
}

TEST(PolarFit, TheGlidesMoveTheClassPolarToTheWingsSinkAndNoFurtherThanWingsDiffer) {
  const auto& pg = detection::class_profile(detection::AircraftClass::kParaglider);
  std::vector<GlideSample> glides;
  for (int i = 0; i < 300; ++i) {
    const double v = 10.0 + 1.5 * std::sin(i * 0.3);
    glides.push_back({v, pg.polar().sink_m_s(v) + 0.2 + 0.5 * std::sin(i * 1.3)});  // 0.2 m/s worse, noisy
  }
  const auto fit = fit_polar(glides, pg);
  ASSERT_TRUE(fit.estimated);
  EXPECT_NEAR(fit.offset_m_s, 0.2, 0.08);
  EXPECT_NEAR(fit.polar.sink_m_s(10.8) - pg.polar().sink_m_s(10.8), fit.offset_m_s, 1e-9);
  for (auto& g : glides) g.sink_m_s -= 1.0;  // glides in rising air all the way
  const auto capped = fit_polar(glides, pg);
  EXPECT_DOUBLE_EQ(capped.offset_m_s, -0.4);
  EXPECT_THAT(capped.note, HasSubstr("the rest is taken to be the air's"));
  EXPECT_FALSE(fit_polar({glides.begin(), glides.begin() + 10}, pg).estimated);
}

// Real recorders' logs (tests/data/real, README there).
namespace {
Flight real(const std::string& name) { return read_igc(std::string(UPDRAFT_TEST_DATA_DIR) + "/real/" + name); }
}  // namespace

TEST(RealLogs, EachRecordersUnitsAreFoundFromItsFixes) {
  const auto syride = read_flight(real("bigflat-first-7000-fixes.igc"));
  EXPECT_EQ(unit_of(syride, "VAT").unit, "0.1 m/s") << unit_of(syride, "VAT").note;
  const auto oudie = read_flight(real("out-and-return-record-first-7000-fixes.igc"));
  EXPECT_EQ(unit_of(oudie, "VAT").unit, "0.01 m/s") << unit_of(oudie, "VAT").note;
  EXPECT_EQ(unit_of(oudie, "GSP").unit, "0.01 km/h") << unit_of(oudie, "GSP").note;
  EXPECT_EQ(unit_of(oudie, "TRT").unit, "deg") << unit_of(oudie, "TRT").note;
  const auto syride_tas = read_flight(real("tri.igc"));
  EXPECT_EQ(unit_of(syride_tas, "TAS").unit, "km/h") << unit_of(syride_tas, "TAS").note;
  const auto flyskyhy = read_flight(real("MurphyJ-2022-03-26.igc"));
  EXPECT_EQ(unit_of(flyskyhy, "GSP").unit, "km/h") << unit_of(flyskyhy, "GSP").note;
}

TEST(RealLogs, EveryParagliderIsReadAsOneAndItsClimbsAreFoundPhonesIncluded) {
  // The yardstick's circling climbs in each (../shared/tools/thermals.py, tests/data/real/README.md).
  const std::map<std::string, std::size_t> yardstick{
      {"MurphyJ-2022-03-26.igc", 7}, {"bigflat-first-7000-fixes.igc", 15}, {"d3p.igc", 20},
      {"flat-xcontest-100.59-first-6000-fixes.igc", 12}, {"napret.igc", 7},
      {"out-and-return-record-first-7000-fixes.igc", 11}, {"skytraxx21-2023-04-15.igc", 2}, {"tri.igc", 2}};
  for (const auto& [name, thermals] : yardstick) {
    const auto r = read_flight(real(name));
    EXPECT_EQ(r.aircraft.aircraft_class, detection::AircraftClass::kParaglider) << name << ": " << r.aircraft.reason;
    EXPECT_FALSE(r.aircraft.reason.empty());
    const auto climbs = find_climbs(r.track);
    EXPECT_GE(10 * climbs.size(), 7 * thermals) << name << ": " << climbs.size() << " of the yardstick's " << thermals;
  }
  EXPECT_EQ(read_flight(real("flat-xcontest-100.59-first-6000-fixes.igc")).altitude, AltitudeSource::kGnss);
  EXPECT_EQ(read_flight(real("napret.igc")).altitude, AltitudeSource::kPressure);
  // and the sailplane flight as a sailplane
  const auto sailplane = read_flight(read_igc(UPDRAFT_SOURCE_DIR "/deploy/flights/olsztyn.igc"));
  EXPECT_EQ(sailplane.aircraft.aircraft_class, detection::AircraftClass::kSailplane) << sailplane.aircraft.reason;
}

TEST(Yardstick, ScoresAsTheWorkspacesIndependentToolsDo) {
  // GIVEN calls at every fix, "rising" for 37 s in every 111 s, on three real logs; THEN the
  // thermals, thermals called, hours of sinking straight flight and false starts are those
  // ../shared/tools/score_track.py gave for the same calls (run once, by hand).
  struct Expect {
    const char* name;
    std::size_t thermals, called, false_starts;
    double sink_h;
  };
  for (const auto& e : {Expect{"napret.igc", 7, 7, 10, 0.3402777777777778}, Expect{"d3p.igc", 20, 20, 23, 0.6555555555555556},
                        Expect{"flat-xcontest-100.59-first-6000-fixes.igc", 12, 12, 2, 0.07694444444444444}}) {
    const auto f = real(e.name);
    std::vector<CallAt> calls;
    for (const auto& x : f.fixes) {
      const double t = static_cast<double>(x.utc_us - f.fixes.front().utc_us) * 1e-6;
      if (!calls.empty() && t <= calls.back().t_s) continue;
      calls.push_back({t, (static_cast<long>(t) / 37) % 3 == 0 ? learning::Verdict::kRising : learning::Verdict::kSinking});
    }
    const auto y = yardstick_score(f, calls);
    EXPECT_EQ(y.thermals, e.thermals) << e.name;
    EXPECT_EQ(y.called, e.called) << e.name;
    EXPECT_EQ(y.false_starts, e.false_starts) << e.name;
    EXPECT_NEAR(y.sinking_hours, e.sink_h, 1e-9) << e.name;
    // Found once and scored many times (a threshold search), it scores the same.
    const auto track = yardstick_track(f);
    const auto again = yardstick_score(track, calls);
    EXPECT_EQ(again.called, y.called) << e.name;
    EXPECT_EQ(again.false_starts, y.false_starts) << e.name;
    EXPECT_EQ(again.rising_sinking_hours, y.rising_sinking_hours) << e.name;
  }
}

TEST(Yardstick, CountsTheHoursOfRisingInSinkingStraightFlight) {
  // GIVEN calls at every fix of a 1-s log: all "rising", then none.
  const auto f = real("napret.igc");
  const auto track = yardstick_track(f);
  ASSERT_GT(track.sinking_hours, 0.1);
  std::vector<CallAt> rising, sinking;
  for (const auto& x : f.fixes) {
    const double t = static_cast<double>(x.utc_us - f.fixes.front().utc_us) * 1e-6;
    if (!rising.empty() && t <= rising.back().t_s) continue;
    rising.push_back({t, learning::Verdict::kRising});
    sinking.push_back({t, learning::Verdict::kSinking});
  }
  // THEN "rising" all along is "rising" in every second of sinking straight flight, and one
  // start at most; never "rising", none.
  const auto all = yardstick_score(track, rising);
  EXPECT_NEAR(all.rising_sinking_hours, track.sinking_hours, 1e-9);
  EXPECT_LE(all.false_starts, 1u);
  EXPECT_EQ(all.called, track.thermals.size());
  const auto none = yardstick_score(track, sinking);
  EXPECT_EQ(none.rising_sinking_hours, 0.0);
  EXPECT_EQ(none.false_starts, 0u);
  EXPECT_EQ(none.called, 0u);
}

TEST(Yardstick, TimesEachCalledThermalFromItsCirclingStart) {
  // GIVEN calls at every fix of a 1-s log, "rising" for 20 s from 12 s after each thermal's
  // circling began; and from 20 s before it
  const auto f = real("napret.igc");
  const auto track = yardstick_track(f);
  ASSERT_GE(track.thermals.size(), 3u);
  const auto calls = [&](double from_s) {
    std::vector<CallAt> out;
    for (const auto& x : f.fixes) {
      const double t = static_cast<double>(x.utc_us - f.fixes.front().utc_us) * 1e-6;
      if (!out.empty() && t <= out.back().t_s) continue;
      bool rising = false;
      for (const auto& th : track.thermals) rising |= t >= th.first + from_s && t < th.first + from_s + 20.0;
      out.push_back({t, rising ? learning::Verdict::kRising : learning::Verdict::kSinking});
    }
    return out;
  };
  // THEN each is called, 12 s late (to the second of the log's fixes); called early, none
  // late; called past the window (40 s on), missed, and no delay counted on top
  const double n = static_cast<double>(track.thermals.size());
  const auto late = yardstick_score(track, calls(12.0));
  EXPECT_EQ(late.called, track.thermals.size());
  EXPECT_GE(late.late_sum_s, 12.0 * n);
  EXPECT_LT(late.late_sum_s, 13.0 * n);
  const auto early = yardstick_score(track, calls(-20.0));
  EXPECT_EQ(early.called, track.thermals.size());
  EXPECT_EQ(early.late_sum_s, 0.0);
  const auto missed = yardstick_score(track, calls(40.0));
  EXPECT_LT(missed.called, track.thermals.size());
  EXPECT_LE(missed.late_sum_s, 30.0 * static_cast<double>(missed.called));
}

namespace updraft::flightlog {
namespace {

TEST(IgcWriter, APositionThatRoundsToZeroIsWrittenNorthOrEastAndReadsBackTheSame) {
  // GIVEN a fix a hair south and west of 0 (less than half of the record's 0.001 minute),
  // (seen in review of the IGC round-trip fuzzer's property): it was written "0000000S", read back as -0,
  // and written again as N, so writer and reader disagreed
  Flight f;
  f.day = 1;
  f.month = 6;
  f.year = 2024;
  Fix x;
  x.utc_us = 36'000'000'000;
  x.latitude_deg = -1e-7;
  x.longitude_deg = -2e-7;
  x.valid_3d = true;
  f.fixes.push_back(x);
  const std::string text = igc_text(f);
  // THEN it is written as 0 north and east, and what is read gives the same text again
  EXPECT_NE(text.find("B1000000000000N00000000EA"), std::string::npos) << text;
  EXPECT_EQ(igc_text(parse_igc(text, "zero.igc")), text);
  // AND a position that rounds to a thousandth of a minute south and west keeps S and W
  f.fixes[0].latitude_deg = -1.0 / 60000;
  f.fixes[0].longitude_deg = -1.0 / 60000;
  EXPECT_NE(igc_text(f).find("B1000000000001S00000001WA"), std::string::npos) << igc_text(f);
}

TEST(IgcWriter, DegreesAsRecordedAreWhatTheReaderGivesBackAndDaysAreItsDays) {
  // GIVEN positions either side of the equator and the meridian, one a hair off a whole
  // minute's rounding, and one that rounds up to the next degree
  Flight f;
  f.day = 29;
  f.month = 2;
  f.year = 2024;
  const std::vector<std::pair<double, double>> at{
      {53.770832, 20.494401}, {-33.9249, -18.4241}, {0.0000083, -0.0000083}, {47.9999999, -122.9999999}};
  for (std::size_t i = 0; i < at.size(); ++i) {
    Fix x;
    x.utc_us = (days_from_civil(2024, 2, 29) * 86400 + 36'000 + static_cast<std::int64_t>(i)) * 1'000'000;
    x.latitude_deg = at[i].first;
    x.longitude_deg = at[i].second;
    x.valid_3d = true;
    f.fixes.push_back(x);
  }
  // THEN as_recorded_deg is, bit for bit, what the reader makes of the written record, and
  // the times read back are the writer's (the reader counts days as days_from_civil does)
  const auto back = parse_igc(igc_text(f), "at.igc");
  ASSERT_EQ(back.fixes.size(), at.size());
  for (std::size_t i = 0; i < at.size(); ++i) {
    EXPECT_EQ(back.fixes[i].latitude_deg, as_recorded_deg(at[i].first)) << i;
    EXPECT_EQ(back.fixes[i].longitude_deg, as_recorded_deg(at[i].second)) << i;
    EXPECT_EQ(back.fixes[i].utc_us, f.fixes[i].utc_us) << i;
  }
  EXPECT_EQ(as_recorded_deg(47.9999999), 48.0);
  EXPECT_EQ(degrees_minutes(47.9999999), (std::pair<long, long>{48, 0}));
  EXPECT_EQ(degrees_minutes(-33.9249), (std::pair<long, long>{33, 55494}));
  // 2024-02-29 is day 19 782 since 1970-01-01; 1970-01-01 is day 0; 2000-03-01 day 11 017.
  EXPECT_EQ(days_from_civil(2024, 2, 29), 19782);
  EXPECT_EQ(days_from_civil(1970, 1, 1), 0);
  EXPECT_EQ(days_from_civil(2000, 3, 1), 11017);
}

}  // namespace
}  // namespace updraft::flightlog
