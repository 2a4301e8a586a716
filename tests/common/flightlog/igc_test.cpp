#include "flightlog/igc.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "flightlog/reading.h"
#include "util/error.h"

using namespace updraft;
using namespace updraft::flightlog;

namespace {

const char* kHeader =
    "AXXXABCFLIGHT:1\n"
    "HFDTE020911\n"
    "HFGTYGLIDERTYPE:ASK 21\n"
    "I073638FXA3941ENL4246TAS4751GSP5254TRT5559VAT6063OAT\n";

std::string message_of(const std::string& text) {
  try {
    parse_igc(text, "t.igc");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Igc, ReadsFixesAndTheirExtensions) {
  const auto f = parse_igc(std::string(kHeader) +
                               "B1024075346078N02025105EA00896008860090351128313276069001110150\r\n"
                               "B1024155346087S02025136WV00894008850090191131613364058-03050150\n",
                           "t.igc");
  EXPECT_EQ(f.year, 2011);
  EXPECT_EQ(f.month, 9);
  EXPECT_EQ(f.day, 2);
  EXPECT_EQ(f.glider_type, "ASK 21");
  ASSERT_EQ(f.fixes.size(), 2u);
  ASSERT_EQ(f.extensions.size(), 7u);
  EXPECT_EQ(f.extensions[2].code, "TAS");
  EXPECT_EQ(f.extensions[2].first, 42u);
  EXPECT_EQ(f.extensions[2].last, 46u);
  const auto& a = f.fixes[0];
  // 2011-09-02 is day 15 219 since 1970: 15219 * 86400 + 10:24:07
  EXPECT_EQ(a.utc_us, (15219LL * 86400 + 10 * 3600 + 24 * 60 + 7) * 1000000LL);
  EXPECT_NEAR(a.latitude_deg, 53 + 46.078 / 60, 1e-12);
  EXPECT_NEAR(a.longitude_deg, 20 + 25.105 / 60, 1e-12);
  EXPECT_TRUE(a.valid_3d);
  EXPECT_EQ(a.pressure_altitude_m, 896);
  EXPECT_EQ(a.gnss_altitude_m, 886);
  // The extensions as written (their units are the recorder's: flightlog/units.h).
  EXPECT_EQ(a.extensions.at("TAS"), 11283);
  EXPECT_EQ(a.extensions.at("GSP"), 13276);
  EXPECT_EQ(a.extensions.at("TRT"), 69);
  EXPECT_EQ(a.extensions.at("VAT"), 111);
  const auto& b = f.fixes[1];
  EXPECT_LT(b.latitude_deg, 0);
  EXPECT_LT(b.longitude_deg, 0);
  EXPECT_FALSE(b.valid_3d);
  EXPECT_EQ(b.extensions.at("VAT"), -305);
  EXPECT_EQ(b.line, 6);
}

TEST(Igc, FollowsAFlightPastMidnightUtc) {
  const auto f = parse_igc(std::string(kHeader) +
                               "B2359585346078N02025105EA00896008860090351128313276069001110150\n"
                               "B0000065346087N02025136EA00894008850090191131613364058-03050150\n"
                               "B0000145346087N02025136EA00894008850090191131613364058-03050150\n",
                           "t.igc");
  EXPECT_EQ(f.fixes[1].utc_us - f.fixes[0].utc_us, 8000000);
  EXPECT_EQ(f.fixes[2].utc_us - f.fixes[1].utc_us, 8000000);
}

TEST(Igc, MissingTrailingExtensionsAreAbsentNotZero) {
  const auto f = parse_igc(std::string(kHeader) + "B1024075346078N02025105EA0089600886009035\n", "t.igc");
  EXPECT_EQ(f.fixes[0].extensions.count("TAS"), 0u);
  EXPECT_EQ(f.fixes[0].extensions.count("VAT"), 0u);
  EXPECT_EQ(f.fixes[0].extensions.at("FXA"), 9);
}

TEST(Igc, NamesTheLineAndFieldOfAMalformedRecord) {
  const std::string h(kHeader);
  EXPECT_EQ(message_of(h + "B10240753460\n"), "t.igc:5: B record has 12 bytes, needs at least 35");
  EXPECT_EQ(message_of(h + "B1024075346078X02025105EA00896008860090351128313276069001110150\n"),
            "t.igc:5: latitude hemisphere 'X' is neither N nor S");
  EXPECT_EQ(message_of(h + "B2561075346078N02025105EA00896008860090351128313276069001110150\n"),
            "t.igc:5: time 256107 is not HHMMSS");
  EXPECT_EQ(message_of(h + "B1024079546078N02025105EA00896008860090351128313276069001110150\n"),
            "t.igc:5: position 95.76797, 20.41842 deg is off the globe");
  EXPECT_EQ(message_of("HFGTYX\nB1024075346078N02025105EA00896008860090351128313276069001110150\n"),
            "t.igc:2: B record before the date (HFDTE)");
  EXPECT_EQ(message_of(h), "t.igc: no fixes (B records)");
  EXPECT_EQ(message_of("HFDTE321311\n"), "t.igc:1: HFDTE: '321311' is no date (DDMMYY)");
  EXPECT_EQ(message_of("HFDTE020911\nI023638FXA\n"), "t.igc:2: I record declares 2 extensions but has 10 bytes, needs 17");
}

TEST(Igc, AnExtensionThatHoldsNoNumberIsLeftOutOfItsFixAndCounted) {
  // GIVEN a TAS with a letter in one fix, and (found by fuzzing, tests/fuzz/igc_fuzz.cpp) one
  // 30 digits wide, which once overflowed the number it was read into (undefined behaviour)
  const auto f = parse_igc(std::string(kHeader) +
                               "B1024075346078N02025105EA0089600886009035112x313276069001110150\n"
                               "B1024085346078N02025105EA00896008860090351128313276069001110150\n",
                           "t.igc");
  EXPECT_EQ(f.fixes[0].extensions.count("TAS"), 0u);
  EXPECT_EQ(f.fixes[0].extensions.at("GSP"), 13276);
  EXPECT_EQ(f.fixes[1].extensions.at("TAS"), 11283);
  ASSERT_EQ(f.unreadable.count("TAS"), 1u);
  EXPECT_EQ(f.unreadable.at("TAS").fixes, 1u);
  EXPECT_EQ(f.unreadable.at("TAS").first_line, 5);
  const auto wide = parse_igc("HFDTE020911\nI013665TAS\nB1024075346078N02025105EA00896008860123456789012345678901234567890\n", "t.igc");
  EXPECT_EQ(wide.fixes[0].extensions.count("TAS"), 0u);
  EXPECT_EQ(wide.unreadable.at("TAS").first_line, 3);
}

TEST(Igc, ReadsTheRealFlight) {
  const auto f = read_igc(UPDRAFT_SOURCE_DIR "/deploy/flights/olsztyn.igc");
  EXPECT_EQ(f.fixes.size(), 2469u);
  const double hours = static_cast<double>(f.fixes.back().utc_us - f.fixes.front().utc_us) * 1e-6 / 3600.0;
  EXPECT_NEAR(hours, 4.9, 0.1);
}

TEST(RealFlight, FindsCirclingClimbsByHand) {
  // GIVEN 60 s straight at 1 Hz, then 90 s circling (20 s per turn) climbing 1.5 m/s, then
  // 60 s straight: one climb from the circling's start to its end, 135 m gained.
  Track t;
  double z = 1000.0;
  for (int i = 0; i < 210; ++i) {
    detection::Observation o;
    o.t_s = i;
    const bool circling = i >= 60 && i < 150;
    // Turning right 18 deg/s while circling, then on along the last heading.
    o.track_rad = std::fmod((std::clamp(i, 60, 149) - 60) * 2 * M_PI / 20.0, 2 * M_PI);
    z += circling ? 1.5 : -0.8;
    o.z_m = z;
    o.m.airspeed_m_s = 25.0;
    o.m.vertical_speed_m_s = circling ? 1.5 : -0.8;
    t.observations.push_back(o);
  }
  const auto climbs = find_climbs(t);
  ASSERT_EQ(climbs.size(), 1u);
  // The first turn shows at 61 s (the track of 61 against 60), the last at 149 s.
  EXPECT_EQ(climbs[0].start_s, 61.0);
  EXPECT_EQ(climbs[0].end_s, 149.0);
  EXPECT_NEAR(climbs[0].gain_m, 88 * 1.5, 1e-9);
  EXPECT_NEAR(climbs[0].rate_m_s, 1.5, 1e-9);
  // Calls: rising 10 s before the climb, and once in the sinking glide afterwards.
  std::vector<CallAt> calls;
  for (int i = 0; i < 210; ++i) {
    const bool rising = (i >= 55 && i < 150) || (i >= 180 && i < 185);
    calls.push_back({static_cast<double>(i), rising ? learning::Verdict::kRising : learning::Verdict::kSinking});
  }
  const auto mask = circling_mask(t);
  std::vector<double> netto(t.observations.size(), -0.5);
  const auto s = score_real_flight(t, climbs, mask, netto, calls);
  ASSERT_EQ(s.climbs.size(), 1u);
  EXPECT_TRUE(s.climbs[0].called);
  EXPECT_NEAR(s.climbs[0].lead_s, climbs[0].start_s - 55.0, 1e-9);  // the episode from 55 s is on at 61 s
  // Two rising episodes start in straight sinking glide: at 55 s and 180 s.
  EXPECT_EQ(s.rising_in_sink, 2u);
  // Straight: the 209 one-second intervals but the 89 that end in circling samples.
  EXPECT_NEAR(s.sink_glide_hours, 120.0 / 3600.0, 1e-12);
  EXPECT_NEAR(s.rising_in_sink_per_hour, 2.0 / (120.0 / 3600.0), 1e-9);
  EXPECT_NEAR(s.rising_fraction_in_climbs, 1.0, 1e-12);

  // An episode that ends before the climb does not call it; a rising inside it does, late.
  for (auto& k : calls) k.verdict = (k.t_s >= 40 && k.t_s < 50) || k.t_s >= 70 ? learning::Verdict::kRising : learning::Verdict::kSinking;
  const auto late = score_real_flight(t, climbs, mask, netto, calls);
  EXPECT_TRUE(late.climbs[0].called);
  EXPECT_NEAR(late.climbs[0].lead_s, 61.0 - 70.0, 1e-9);
  for (auto& k : calls) k.verdict = learning::Verdict::kUncertain;
  EXPECT_FALSE(score_real_flight(t, climbs, mask, netto, calls).climbs[0].called);
}

TEST(RealFlight, WithoutAirspeedOrTeVarioItSaysSoAndAddsNoClimbFromGroundSpeed) {
  // GIVEN a log with positions and altitudes only (no I record), with a repeated fix and an
  // invalid one
  const auto f = parse_igc("HFDTE020911\n"
                           "B1000005300000N02000000EA0100001000\n"
                           "B1000085300100N02000000EA0100801008\n"  // 185 m north, +8 m in 8 s
                           "B1000085300100N02000000EA0100801008\n"  // the same again
                           "B1000165300200N02000000EV0101601016\n"  // no valid GNSS fix
                           "B1000245300300N02000000EA0102401024\n",
                           "t.igc");
  const auto t = read_flight(f).track;
  // THEN the repeated and invalid fixes are left out, the climb is from the altitudes, and
  // ground speed stands in for airspeed without a total-energy correction from it
  ASSERT_EQ(t.observations.size(), 2u);  // the first fix has no rate yet
  EXPECT_NEAR(t.observations[0].m.vertical_speed_m_s, 1.0, 1e-9);
  EXPECT_NEAR(t.observations[0].m.airspeed_m_s, t.observations[0].m.ground_speed_m_s, 1e-12);
  EXPECT_NEAR(t.observations[0].m.ground_speed_m_s, 0.1 / 60.0 * M_PI / 180.0 * 6371000.0 / 8.0, 1e-6);
  EXPECT_TRUE(t.observations[0].te_compensated);  // i.e. nothing added to the climb
  EXPECT_NEAR(t.observations[1].m.vertical_speed_m_s, 1.0, 1e-9);  // 16 m in the 16 s since the last kept fix
  std::string notes;
  for (const auto& n : t.notes) notes += n + "\n";
  EXPECT_NE(notes.find("airspeed: no TAS and no circle to find the wind from"), std::string::npos) << notes;
  EXPECT_NE(notes.find("climb: no vario (VAT, VAR)"), std::string::npos) << notes;
  EXPECT_NE(notes.find("1 fixes repeating the time of the one before left out"), std::string::npos) << notes;
  EXPECT_NE(notes.find("1 fixes without a valid 3D GNSS fix (validity V) left out"), std::string::npos) << notes;
}
