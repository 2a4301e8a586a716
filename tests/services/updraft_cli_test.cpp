// End to end through the real command: the quick preset, bad input, interruption.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "detection/detectors.h"
#include "experiment/config.h"
#include "experiment/detector_settings.h"
#include "flightlog/reading.h"
#include "learning/classifier.h"
#include "physics/glide.h"
#include "results.pb.h"
#include "support/subprocess.h"
#include "util/units.h"

using namespace std::chrono_literals;
using updraft::test::run_command;
using updraft::test::Subprocess;
using updraft::test::read_file;
using updraft::test::TempDir;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

namespace {

const std::string kUpdraft = UPDRAFT_BIN_DIR "/updraft";
const std::string kPresets = UPDRAFT_SOURCE_DIR "/deploy/experiments";

}  // namespace

TEST(UpdraftCli, QuickPresetWritesTheWholeFolderAndRepeatsByteForByte) {
  TempDir tmp;
  const std::string a = tmp.path() + "/a";
  const std::string b = tmp.path() + "/b";
  std::string err;
  ASSERT_EQ(run_command({kUpdraft, "sweep", "--in-process", kPresets + "/quick.textproto", "--out", a}, nullptr, &err), 0)
      << err;
  for (const char* f : {"results.pb", "results.json", "report.md", "model.pb", "glide.csv", "polar.csv", "zones.csv",
                        "margins.csv", "fig3_cl_cd.png", "fig4_cl_alpha.png", "fig5_ld_alpha.png", "sink_polar.png",
                        "fig6_zone_alpha.png", "fig8_margin_alpha_0.png", "fig9_margin_alpha_1.png",
                        "fig10_margin_alpha_2.png"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(a) / f)) << f;
  }
  const std::string report = read_file(fs::path(a) / "report.md");
  // The report prints what was computed: the Reynolds number of the steady glide at -1 deg,
  // computed here from the same experiment by the physics library, ...
  const auto spec = updraft::experiment::load_experiment(kPresets + "/quick.textproto");
  const auto glide = updraft::physics::steady_glide(spec.aircraft, updraft::deg_to_rad(-1.0), {}, 0.0);
  EXPECT_THAT(report, ::testing::ContainsRegex(fmt::format("\\| -1 \\| {:.2f} \\| [0-9.]+ \\| [0-9.]+ \\| {:.0f} \\| 123096 \\|",
                                                           glide.airspeed_m_s, glide.reynolds_number)))
      << report;
  // ... and the widest zone of uncertainty, recomputed here from the per-w medians in
  // results.pb (the hull of the grid points whose median output misses its target).
  updraft::results::SweepResults results;
  ASSERT_TRUE(results.ParseFromString(read_file(fs::path(a) / "results.pb")));
  ASSERT_EQ(results.alpha_size(), 7);
  const double tol = spec.proto.sweep().certainty_tolerance();
  const double half_step = 0.5 * spec.proto.sweep().w_eval_step_m_s();
  double widest = 0.0;
  for (const auto& alpha : results.alpha()) {
    double lo = 1e9, hi = -1e9;
    for (const auto& m : alpha.margin()) {
      const double target = m.w_m_s() > 0 ? 1.0 : -1.0;
      if (std::abs(m.output_median() - target) > tol) {
        lo = std::min(lo, m.w_m_s() - half_step);
        hi = std::max(hi, m.w_m_s() + half_step);
      }
    }
    const double width = hi > lo ? hi - lo : 0.0;
    EXPECT_NEAR(alpha.zone_median().width_m_s(), width, 1e-9) << alpha.alpha_deg();
    widest = std::max(widest, width);
  }
  EXPECT_GT(widest, 0.0);
  EXPECT_THAT(report, HasSubstr(fmt::format("| maximum zone width | 0.6 m/s | {:.3f} m/s", widest))) << report;
  EXPECT_THAT(read_file(fs::path(a) / "results.json"), HasSubstr("\"zone_misclassified\""));

  ASSERT_EQ(run_command({kUpdraft, "sweep", "--in-process", kPresets + "/quick.textproto", "--out", b, "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  EXPECT_EQ(read_file(fs::path(a) / "results.pb"), read_file(fs::path(b) / "results.pb"));
  EXPECT_EQ(read_file(fs::path(a) / "results.json"), read_file(fs::path(b) / "results.json"));
  EXPECT_EQ(read_file(fs::path(a) / "model.pb"), read_file(fs::path(b) / "model.pb"));
  // No staging folder left behind.
  for (const auto& e : fs::directory_iterator(tmp.path())) EXPECT_THAT(e.path().string(), ::testing::Not(HasSubstr("partial")));
}

TEST(UpdraftCli, EveryCommandRegistersItselfInItsOrderAndAnswersItsOwnHelp) {
  // GIVEN the command, whose main knows no subcommand by name (services/updraft/command.h)
  std::string out;
  ASSERT_EQ(run_command({kUpdraft, "--help"}, &out, nullptr), 0);
  // THEN --help lists every command's file, in the order they register with
  std::vector<std::string> listed;
  std::istringstream in(out.substr(out.find("Subcommands:")));
  for (std::string line; std::getline(in, line);)
    if (line.rfind("  ", 0) == 0 && line.size() > 2 && line[2] != ' ') listed.push_back(line.substr(2, line.find(' ', 2) - 2));
  const std::vector<std::string> expected{"sweep",   "run",      "pki",       "echo",  "record", "play",
                                          "bridge",  "live",     "web",       "dds-profile", "flight", "replay",
                                          "compare", "simulate", "benchmark", "study", "report"};
  EXPECT_EQ(listed, expected) << out;
  // ... and each parses its own options: its help names it and an option of its own
  const std::map<std::string, std::string> own{
      {"sweep", "--in-process"},   {"run", "--workers"},         {"pki", "init"},         {"echo", "--writer"},
      {"record", "--chunk-s"},     {"play", "--wait-readers"},   {"bridge", "--foxglove"}, {"live", "--method"},
      {"web", "--port"},           {"dds-profile", "--peers"},   {"flight", "--learned-model"},
      {"replay", "--aircraft-id"}, {"compare", "--ekf-q"},       {"simulate", "--intervals"},
      {"benchmark", "manifest"},   {"study", "--workers"},       {"report", "folder"}};
  for (const auto& name : expected) {
    std::string help;
    EXPECT_EQ(run_command({kUpdraft, name, "--help"}, &help, nullptr), 0) << name;
    EXPECT_THAT(help, HasSubstr("updraft " + name)) << help;
    EXPECT_THAT(help, HasSubstr(own.at(name))) << help;
  }
  // ... and a command's own checks still run after parsing: sweep without --in-process, a
  // bridge whose map origin is off the flat earth
  std::string err;
  EXPECT_EQ(run_command({kUpdraft, "sweep"}, nullptr, &err), 2);
  EXPECT_THAT(err, HasSubstr("add --in-process"));
  err.clear();
  EXPECT_EQ(run_command({kUpdraft, "bridge", "--foxglove", "0", "--origin", "95,3"}, nullptr, &err), 2);
  EXPECT_THAT(err, HasSubstr("bridge: --origin 95,3 is out of range (latitude [-89, 89]"));
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST(UpdraftCli, BadExperimentIsOneErrorLineAndExitTwo) {
  TempDir tmp;
  const std::string path = tmp.path() + "/bad.textproto";
  std::string text = read_file(kPresets + "/quick.textproto");
  text.replace(text.find("runs: 8"), 7, "runs: 0");
  text.replace(text.find("../aircraft/"), 12, kPresets + "/../aircraft/");
  std::ofstream(path) << text;
  std::string err;
  EXPECT_EQ(run_command({kUpdraft, "sweep", "--in-process", path, "--out", tmp.path() + "/o"}, nullptr, &err), 2);
  EXPECT_THAT(err, HasSubstr(path + ":"));
  EXPECT_THAT(err, HasSubstr("sweep.runs: 0 is out of range"));
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(fs::exists(tmp.path() + "/o"));
}

TEST(UpdraftCli, AFarmGivenAProgressDescriptorThatIsNotOpenSaysSoAndDoesNotStart) {
  // (updraft run gives its farm a pipe there; a descriptor nobody opened is a mistake, said
  // before any participant is made)
  TempDir tmp;
  std::string err;
  EXPECT_NE(run_command({UPDRAFT_BIN_DIR "/updraft-farm", kPresets + "/quick.textproto", "--out", tmp.path() + "/o",
                         "--progress-fd", "213"},
                        nullptr, &err),
            0);
  EXPECT_THAT(err, HasSubstr("--progress-fd: descriptor 213 is not an open descriptor above 2"));
  EXPECT_FALSE(fs::exists(tmp.path() + "/o"));
}

TEST(UpdraftCli, InterruptedSweepLeavesNoFolder) {
  TempDir tmp;
  const std::string out = tmp.path() + "/paper";
  Subprocess p({kUpdraft, "sweep", "--in-process", kPresets + "/paper.textproto", "--out", out});
  // Wait for the first progress line, then interrupt.
  ASSERT_TRUE(p.wait_for_stderr([](const std::string& e) { return e.find(" runs, ") != std::string::npos; }, 60s))
      << p.stderr_text();
  p.signal(SIGINT);
  EXPECT_EQ(p.wait(30s), 130) << p.stderr_text();
  EXPECT_THAT(p.stderr_text(), HasSubstr("interrupted"));
  EXPECT_FALSE(fs::exists(out));
  EXPECT_TRUE(fs::is_empty(tmp.path()));
}

TEST(UpdraftCli, ARealFlightScoredForEveryDetector) {
  // GIVEN the real flight and a model from the quick sweep
  TempDir tmp;
  std::string err;
  ASSERT_EQ(run_command({kUpdraft, "sweep", "--in-process", kPresets + "/quick.textproto", "--out", tmp.path() + "/q",
                         "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  const std::string igc = UPDRAFT_SOURCE_DIR "/deploy/flights/olsztyn.igc";
  const std::string out = tmp.path() + "/flight";
  // WHEN `updraft flight` scores it
  ASSERT_EQ(run_command({kUpdraft, "flight", igc, "--model", tmp.path() + "/q/model.pb", "--out", out, "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // THEN the report and its data agree: the climbs found, each method's calls per climb, and
  // one row per observation with every method's verdict
  const std::string json = read_file(out + "/score.json");
  const std::string csv = read_file(out + "/track.csv");
  const std::string md = read_file(out + "/report.md");
  std::size_t rows = 0, climbing_rows = 0;
  std::istringstream lines(csv);
  std::string header, line;
  std::getline(lines, header);
  EXPECT_EQ(header,
            "time_s,x_m,y_m,z_m,airspeed_m_s,vario_m_s,netto_m_s,circling,climb,verdict_netto,output_netto,"
            "verdict_ekf,output_ekf,verdict_locator,output_locator,verdict_neuron,output_neuron,verdict_learned,output_learned");
  int last_climb = -1, climbs = 0;
  while (std::getline(lines, line)) {
    ++rows;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    const int climb = std::stoi(f[8]);
    if (climb >= 0) ++climbing_rows;
    if (climb > last_climb) {
      EXPECT_EQ(climb, last_climb + 1);
      ++climbs;
      last_climb = climb;
    }
  }
  EXPECT_GT(rows, 2400u);  // 2 469 fixes, the first has no rate yet
  EXPECT_GE(climbs, 20);   // the pilot circled about 30 times
  EXPECT_LE(climbs, 35);
  EXPECT_GT(climbing_rows, 300u);
  EXPECT_THAT(json, HasSubstr(fmt::format("\"observations\": {}", rows)));
  EXPECT_THAT(md, HasSubstr(fmt::format("{} circling climbs found", climbs)));
  for (const char* m : {"| netto | ", "| ekf | ", "| locator | ", "| neuron | "}) EXPECT_THAT(md, HasSubstr(m));
  EXPECT_THAT(md, HasSubstr("alpha_rad"));  // the neuron says what the log lacks
  // Computed scores: the netto variometer calls most of the pilot's climbs before they
  // start, and says "rising" in only part of the flight.
  const auto score = nlohmann::json::parse(json);
  ASSERT_EQ(score["climbs"].size(), static_cast<std::size_t>(climbs));
  const auto& netto = score["methods"]["netto"];
  EXPECT_GE(netto["climbs_called"].get<int>(), climbs * 3 / 4);
  EXPECT_GT(netto["median_lead_s"].get<double>(), 0.0);
  EXPECT_GT(netto["rising_fraction_of_calls"].get<double>(), 0.2);
  EXPECT_LT(netto["rising_fraction_of_calls"].get<double>(), 0.8);
  EXPECT_GT(netto["rising_fraction_while_climbing"].get<double>(), 0.8);
  for (const auto& c : score["climbs"]) EXPECT_GT(c["gain_m"].get<double>(), 30.0);

  // A bad polar is one line naming the option.
  EXPECT_EQ(run_command({kUpdraft, "flight", igc, "--polar", "80:0.7,100", "--out", out + "2", "--no-plots",
                         "--model", tmp.path() + "/q/model.pb"},
                        nullptr, &err),
            2);
  EXPECT_THAT(err, HasSubstr("--polar '80:0.7,100': '100' is not AIRSPEED_KMH:SINK_M_S"));

  // AND with a 10-s confirmation (the models of the first run), each method says "rising" in
  // no row where it did not before, and every method but the neuron (rising on one fix in
  // several) starts it less often
  const std::string held = out + "-confirmed";
  ASSERT_EQ(run_command({kUpdraft, "flight", igc, "--model", tmp.path() + "/q/model.pb", "--learned-model",
                         tmp.path() + "/learned-model/model.pb", "--confirm-s", "10", "--out", held, "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  const auto verdicts = [](const std::string& text) {
    std::vector<std::vector<bool>> rising(5);
    std::istringstream in(text);
    std::string row;
    std::getline(in, row);
    while (std::getline(in, row)) {
      std::vector<std::string> f;
      std::stringstream ss(row);
      for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
      f.resize(19);  // a row where none has called yet ends at its last value
      for (std::size_t m = 0; m < 5; ++m) rising[m].push_back(f[9 + 2 * m] == "2");  // learning::Verdict::kRising
    }
    return rising;
  };
  const auto plain = verdicts(csv), confirmed = verdicts(read_file(held + "/track.csv"));
  const auto starts = [](const std::vector<bool>& r) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < r.size(); ++i) n += r[i] && (i == 0 || !r[i - 1]);
    return n;
  };
  for (std::size_t m = 0; m < 5; ++m) {
    ASSERT_EQ(confirmed[m].size(), plain[m].size());
    std::size_t extra = 0;
    for (std::size_t i = 0; i < plain[m].size(); ++i) extra += confirmed[m][i] && !plain[m][i];
    EXPECT_EQ(extra, 0u) << "method " << m;
    if (m != 3) {
      EXPECT_LT(starts(confirmed[m]), starts(plain[m])) << "method " << m;
    }
  }
  EXPECT_GT(starts(confirmed[0]), 0u);

  // AND with a settings file (as `updraft benchmark` writes them), each method it names runs
  // with its settings, the others as before: netto's calls are those of a netto detector
  // with them, run here on the log as `updraft flight` reads it
  const std::string settings = tmp.path() + "/settings.textproto";
  std::ofstream(settings) << "method { method: \"netto\" threshold_m_s: 1.2 off_m_s: 0.6 confirm_s: 2 }\n"
                             "method { method: \"learned\" rising_on: 0.9 rising_off: 0.8 }\n";
  const std::string given = out + "-settings";
  ASSERT_EQ(run_command({kUpdraft, "flight", igc, "--model", tmp.path() + "/q/model.pb", "--learned-model",
                         tmp.path() + "/learned-model/model.pb", "--settings", settings, "--out", given, "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  const auto with_settings = verdicts(read_file(given + "/track.csv"));
  const auto reading = updraft::flightlog::read_flight(updraft::flightlog::read_igc(igc));
  updraft::detection::DetectorOptions netto_options;
  netto_options.netto.threshold_m_s = 1.2;
  netto_options.netto.off_m_s = 0.6;
  netto_options.confirm_s = 2.0;
  auto netto_detector = updraft::detection::make_detector(netto_options, reading.polar.polar);
  std::vector<bool> by_hand;
  for (const auto& o : reading.track.observations) {
    const auto c = netto_detector->observe(o);
    by_hand.push_back(c && c->verdict == updraft::learning::Verdict::kRising);
  }
  EXPECT_EQ(with_settings[0], by_hand);
  EXPECT_NE(with_settings[0], plain[0]);
  EXPECT_GT(starts(with_settings[0]), 0u);
  EXPECT_EQ(with_settings[1], plain[1]);  // the EKF: not named, its defaults
  // the learned one "rising" above 0.9 of its output: in fewer rows
  EXPECT_LT(std::count(with_settings[4].begin(), with_settings[4].end(), true), std::count(plain[4].begin(), plain[4].end(), true));
  // and a settings file with --confirm-s, or a bad one, is refused in one line
  EXPECT_NE(run_command({kUpdraft, "flight", igc, "--settings", settings, "--confirm-s", "5", "--out", given + "2"}, nullptr, &err),
            0);
  EXPECT_THAT(err, HasSubstr("excludes"));
  std::ofstream(settings) << "method { method: \"netto\" threshold_m_s: 12 }\n";
  EXPECT_EQ(run_command({kUpdraft, "flight", igc, "--model", tmp.path() + "/q/model.pb", "--learned-model",
                         tmp.path() + "/learned-model/model.pb", "--settings", settings, "--out", given + "3", "--no-plots"},
                        nullptr, &err),
            2);
  EXPECT_THAT(err, HasSubstr(settings + ": method[0].threshold_m_s: 12 is out of range"));
}

TEST(UpdraftCli, CompareScoresEveryDetectorOpenAndClosedLoop) {
  // GIVEN the shipped scenario (it trains its own neuron first)
  TempDir tmp;
  std::string err;
  const std::string out = tmp.path() + "/cmp";
  // WHEN compared with 2 gliders per method
  ASSERT_EQ(run_command({kUpdraft, "compare", kPresets + "/scenario-allen.textproto", "--gliders", "2", "--out", out,
                         "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // THEN both tables list every method, and the JSON agrees with the flights it counts
  const std::string md = read_file(out + "/comparison.md");
  const std::string json = read_file(out + "/comparison.json");
  EXPECT_THAT(md, HasSubstr("## Open loop"));
  EXPECT_THAT(md, HasSubstr("## Closed loop"));
  for (const char* m : {"| neuron | ", "| netto | ", "| ekf | ", "| locator | "}) {
    const auto first = md.find(m);
    ASSERT_NE(first, std::string::npos) << m;
    EXPECT_NE(md.find(m, first + 1), std::string::npos) << m << " in both tables";
  }
  const auto all = nlohmann::json::parse(json);
  const auto& j = all["scenarios"]["scenario-allen"];
  EXPECT_EQ(j["gliders"], 2);
  for (const char* loop : {"open_loop", "closed_loop"})
    for (const char* m : {"neuron", "netto", "ekf", "locator", "learned"}) {
      EXPECT_EQ(j[loop]["methods"][m]["flights"], 2) << loop << " " << m;
      EXPECT_GT(j[loop]["methods"][m]["hours"].get<double>(), 0.0) << loop << " " << m;
      // Every interval holds its value.
      const auto& fa = j[loop]["methods"][m]["false_alarms_per_hour"];
      EXPECT_LE(fa["lo"].get<double>(), fa["value"].get<double>()) << loop << " " << m;
      EXPECT_GE(fa["hi"].get<double>(), fa["value"].get<double>()) << loop << " " << m;
    }
  // Computed: gliding the course loses height; circling on the netto variometer's calls
  // in the scenario's thermals does better, and the EKF finds centres near the true ones.
  const double straight = j["closed_loop"]["straight_glide_gain_m_per_h"].get<double>();
  EXPECT_LT(straight, 0.0);
  EXPECT_GT(j["closed_loop"]["methods"]["netto"]["altitude_gain_m_per_h"]["value"].get<double>(), straight);
  EXPECT_LT(j["closed_loop"]["methods"]["ekf"]["median_centre_error_m"].get<double>(), 100.0);
  EXPECT_TRUE(j["open_loop"]["methods"]["netto"]["altitude_gain_m_per_h"]["value"].is_null());
  EXPECT_TRUE(j["open_loop"]["methods"]["netto"]["mean_nees"]["value"].is_null());  // no estimate, no NEES
  EXPECT_GT(j["open_loop"]["methods"]["ekf"]["mean_nees"]["value"].get<double>(), 0.0);
  EXPECT_THAT(md, HasSubstr("| learned | "));
  // The EKF at every default setting of its noises, one named the most consistent.
  ASSERT_EQ(j["ekf_tuning"].size(), 7u);
  int consistent = 0;
  for (const auto& e : j["ekf_tuning"]) consistent += e["most_consistent"].get<bool>() ? 1 : 0;
  EXPECT_EQ(consistent, 1);
  EXPECT_THAT(md, HasSubstr("### The EKF's process noise"));
  EXPECT_THAT(err, HasSubstr("training one first (8 runs of scenario-allen)"));
}

TEST(UpdraftCli, AStudySweepsEveryVariantAndResumes) {
  TempDir tmp;
  std::string err;
  const std::string study = UPDRAFT_TEST_DATA_DIR "/studies/tiny.textproto";
  const std::string out = tmp.path() + "/study";
  // WHEN the tiny study runs
  ASSERT_EQ(run_command({kUpdraft, "study", study, "--out", out, "--no-plots"}, nullptr, &err), 0) << err;
  // THEN each variant has a whole output folder, and the base is the base experiment's sweep
  for (const char* v : {"base", "skewed", "vy-only"})
    for (const char* f : {"results.pb", "report.md", "model.pb"}) EXPECT_TRUE(fs::exists(out + "/" + v + "/" + f)) << v << f;
  ASSERT_EQ(run_command({kUpdraft, "sweep", "--in-process", kPresets + "/quick.textproto", "--out", tmp.path() + "/q",
                         "--no-plots"},
                        nullptr, &err),
            0);
  // The same sweep: every byte but the polar file's name, which the study's own copy of the
  // experiment (in .experiments/) gives relative to itself.
  auto without_polar_name = [](const std::string& bytes) {
    updraft::results::SweepResults r;
    EXPECT_TRUE(r.ParseFromString(bytes));
    r.mutable_experiment()->mutable_aircraft()->clear_polar_file();
    return r.SerializeAsString();
  };
  EXPECT_EQ(without_polar_name(read_file(out + "/base/results.pb")), without_polar_name(read_file(tmp.path() + "/q/results.pb")));
  EXPECT_NE(without_polar_name(read_file(out + "/skewed/results.pb")), without_polar_name(read_file(out + "/base/results.pb")));
  const std::string md = read_file(out + "/study.md");
  for (const char* row : {"| base | – | (base) |", "| skewed | training w |", "| vy-only | inputs |"})
    EXPECT_THAT(md, HasSubstr(row));
  EXPECT_THAT(md, HasSubstr("## Which variants reproduce the paper's findings"));
  // A second run keeps what is done.
  ASSERT_EQ(run_command({kUpdraft, "study", study, "--out", out, "--no-plots"}, nullptr, &err), 0) << err;
  EXPECT_THAT(err, HasSubstr("skewed already swept, kept"));
  EXPECT_EQ(read_file(out + "/study.md"), md);
}

TEST(UpdraftCli, AStudyThroughTheFarmGivesTheInProcessBytes) {
  // GIVEN the tiny study swept in process
  TempDir tmp;
  std::string err;
  const std::string study = UPDRAFT_TEST_DATA_DIR "/studies/tiny.textproto";
  ASSERT_EQ(run_command({kUpdraft, "study", study, "--out", tmp.path() + "/a", "--no-plots"}, nullptr, &err), 0) << err;
  // WHEN it is swept again over DDS, all variants as one sweep through the farm, 2 workers
  ASSERT_EQ(run_command({kUpdraft, "study", study, "--out", tmp.path() + "/b", "--no-plots", "--workers", "2",
                         "--domain", "193"},
                        nullptr, &err),
            0)
      << err;
  // THEN every variant's results are byte-identical, and the farm said it computed them
  // together
  for (const char* v : {"base", "skewed", "vy-only"}) {
    EXPECT_EQ(read_file(tmp.path() + "/a/" + v + "/results.pb"), read_file(tmp.path() + "/b/" + v + "/results.pb")) << v;
    EXPECT_THAT(read_file(tmp.path() + "/b/" + v + "/report.md"), HasSubstr("one of 3 experiments swept together")) << v;
  }
  EXPECT_THAT(err, HasSubstr("3 variant(s), 168 runs, as one sweep through the farm with 2 workers"));
  EXPECT_THAT(read_file(tmp.path() + "/b/study.md"), HasSubstr("swept over DDS through the farm as one sweep, 2 workers"));
  // ... and the variants' experiment files are there for the farm's processes to read
  EXPECT_TRUE(fs::exists(tmp.path() + "/b/.experiments/skewed.textproto"));
  // WHEN one variant's folder is gone and the study runs again through the farm
  fs::remove_all(tmp.path() + "/b/vy-only");
  ASSERT_EQ(run_command({kUpdraft, "study", study, "--out", tmp.path() + "/b", "--no-plots", "--workers", "2",
                         "--domain", "193"},
                        nullptr, &err),
            0)
      << err;
  // THEN the others are kept and that one alone is swept, into its own folder all the same
  EXPECT_THAT(err, HasSubstr("base already swept, kept"));
  EXPECT_THAT(err, HasSubstr("skewed already swept, kept"));
  EXPECT_THAT(err, HasSubstr("1 variant(s), 56 runs, as one sweep through the farm"));
  EXPECT_EQ(read_file(tmp.path() + "/a/vy-only/results.pb"), read_file(tmp.path() + "/b/vy-only/results.pb"));
  EXPECT_FALSE(fs::exists(tmp.path() + "/b/results.pb"));
}

TEST(UpdraftCli, AReplicatedStudyIsOneSweepThroughTheFarmWithTheInProcessBytesAndCountsItsSeeds) {
  // GIVEN the replicated study (the quick preset and a noisy variant, each again from 3 seeds,
  // the noisy one's control outputs averaged over 4 draws) swept in process
  TempDir tmp;
  std::string err;
  const std::string study = UPDRAFT_TEST_DATA_DIR "/studies/replicated.textproto";
  ASSERT_EQ(run_command({kUpdraft, "study", study, "--out", tmp.path() + "/a", "--no-plots"}, nullptr, &err), 0) << err;
  // WHEN it is swept again through the farm, every replicate in the one sweep
  ASSERT_EQ(run_command({kUpdraft, "study", study, "--out", tmp.path() + "/b", "--no-plots", "--workers", "2", "--domain",
                         "195"},
                        nullptr, &err),
            0)
      << err;
  EXPECT_THAT(err, HasSubstr("8 variant(s), 448 runs, as one sweep through the farm with 2 workers"));
  // THEN every replicate's results are the in-process bytes
  for (const char* v : {"base", "noisy", "base__seed-2", "noisy__seed-1", "noisy__seed-3"})
    EXPECT_EQ(read_file(tmp.path() + "/a/" + v + "/results.pb"), read_file(tmp.path() + "/b/" + v + "/results.pb")) << v;
  // and study.md counts the seeds where each finding holds, as study.json does
  const std::string md = read_file(tmp.path() + "/a/study.md");
  EXPECT_THAT(md, HasSubstr("## Replicated over 3 seeds"));
  EXPECT_THAT(md, HasSubstr("### The study's answer, seed by seed"));
  const auto j = nlohmann::json::parse(read_file(tmp.path() + "/a/study.json"));
  ASSERT_EQ(j["replicated"].size(), 2u);
  for (const auto& f : j["replicated"]) {
    EXPECT_EQ(f["seeds"], 3);
    EXPECT_LE(f["varies_with_alpha"].get<int>(), 3);
    EXPECT_THAT(md, HasSubstr(fmt::format("{} ({} of 3; its widest alpha", f["varies_with_alpha"].get<int>() >= 3 ? "holds" : "fails",
                                          f["varies_with_alpha"].get<int>())));
  }
  // The main table lists the variants, not their replicates.
  EXPECT_EQ(j["variants"].size(), 2u);
}

TEST(UpdraftCli, SimulatedLogsAreScoredAgainstTheirTruthAtEveryIntervalWithAndWithoutTas) {
  // GIVEN two simulated flights written as IGC logs at 2 and 8 s, with and without TAS
  TempDir tmp;
  std::string err;
  const std::string logs = tmp.path() + "/logs";
  ASSERT_EQ(run_command({kUpdraft, "simulate", kPresets + "/scenario-xc.textproto", "--igc", logs, "--gliders", "2",
                         "--intervals", "2,8"},
                        nullptr, &err),
            0)
      << err;
  ASSERT_TRUE(std::filesystem::is_regular_file(logs + "/scenario-xc-g1-discus-2b-2s.igc"));
  ASSERT_TRUE(std::filesystem::is_regular_file(logs + "/scenario-xc-g1-discus-2b-2s.truth.json"));
  ASSERT_TRUE(std::filesystem::is_regular_file(logs + "/scenario-xc-g2-ask-21-8s-notas.igc"));
  // WHEN every detector runs on the folder
  ASSERT_EQ(run_command({kUpdraft, "sweep", "--in-process", kPresets + "/quick.textproto", "--out", tmp.path() + "/q",
                         "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  const std::string out = tmp.path() + "/flights";
  ASSERT_EQ(run_command({kUpdraft, "flight", logs, "--out", out, "--model", tmp.path() + "/q/model.pb"}, nullptr, &err), 0)
      << err;
  // THEN each log is scored against its truth, the climbs found are those the glider
  // circled in, and the summary has every method at every interval, with and without TAS
  const auto score = nlohmann::json::parse(read_file(out + "/scenario-xc-g1-discus-2b-2s/score.json"));
  EXPECT_GT(score["truth"]["climbs_circled"].get<int>(), 0);
  EXPECT_EQ(score["truth"]["climbs_found"], score["truth"]["climbs_circled"]);
  EXPECT_GT(score["methods"]["netto"]["truth"]["encounters"].get<int>(), 0);
  EXPECT_THAT(read_file(out + "/scenario-xc-g1-discus-2b-2s/report.md"), HasSubstr("## Against the truth"));
  const std::string md = read_file(out + "/flights.md");
  for (const char* row : {"| netto | 2 s | yes | 2 |", "| netto | 2 s | no | 2 |", "| ekf | 8 s | yes | 2 |",
                          "| locator | 8 s | no | 2 |"})
    EXPECT_THAT(md, HasSubstr(row)) << md;
}

TEST(UpdraftCli, AParagliderAndAHangGliderLoggedWithoutTasHaveTheirClassWindAndPolarFromTheLog) {
  // GIVEN a paraglider and a hang glider through the scenario's thermals in its 4 m/s wind,
  // logged every second without TAS or vario, and a neuron to run beside the other detectors
  TempDir tmp;
  std::string err;
  const std::string logs = tmp.path() + "/logs";
  ASSERT_EQ(run_command({kUpdraft, "simulate", kPresets + "/scenario-xc.textproto", "--igc", logs, "--gliders", "2",
                         "--types", "paraglider,hang-glider", "--intervals", "1", "--tas", "without"},
                        nullptr, &err),
            0)
      << err;
  ASSERT_EQ(run_command({kUpdraft, "sweep", "--in-process", kPresets + "/quick.textproto", "--out", tmp.path() + "/q",
                         "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // WHEN `updraft flight` reads them with no --polar
  const std::string out = tmp.path() + "/flights";
  ASSERT_EQ(run_command({kUpdraft, "flight", logs, "--out", out, "--model", tmp.path() + "/q/model.pb", "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // THEN each is read as its class, and the wind from its circles and the polar from its
  // glides come within their stated errors (0.5 m/s, 0.2 m/s at its cruise speed) of the truth
  for (const auto& [stem, cls] : std::vector<std::pair<std::string, std::string>>{
           {"scenario-xc-g1-paraglider-1s-notas", "paraglider"}, {"scenario-xc-g2-hang-glider-1s-notas", "hang-glider"}}) {
    const auto score = nlohmann::json::parse(read_file(out + "/" + stem + "/score.json"));
    EXPECT_EQ(score["reading"]["aircraft_class"], cls) << stem;
    EXPECT_TRUE(score["reading"]["polar_estimated"].get<bool>()) << stem;
    EXPECT_GT(score["reading"]["circles"].get<int>(), 3) << stem;
    EXPECT_LT(score["truth"]["wind_error_m_s"].get<double>(), 0.5) << stem;
    EXPECT_LT(std::abs(score["truth"]["polar_error_at_cruise_m_s"].get<double>()), 0.2) << stem;
    const std::string md = read_file(out + "/" + stem + "/report.md");
    EXPECT_THAT(md, HasSubstr("What was estimated from the flight itself:")) << stem;
    EXPECT_THAT(md, HasSubstr("- wind: ")) << stem;
    EXPECT_THAT(md, HasSubstr("airspeed: no TAS: the ground velocity less the circles' wind")) << stem;
    EXPECT_THAT(md, HasSubstr("Wind from the circles:")) << stem;
  }
}

TEST(UpdraftCli, APhoneLogWithoutABarometerIsReadByItsGnssHeightAndBadLogsAreOneLineNamingTheRecord) {
  TempDir tmp;
  std::string err;
  ASSERT_EQ(run_command({kUpdraft, "sweep", "--in-process", kPresets + "/quick.textproto", "--out", tmp.path() + "/q",
                         "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // GIVEN a phone's log (pressure altitude 00000 in every fix, the glider named)
  const std::string igc = UPDRAFT_TEST_DATA_DIR "/real/flat-xcontest-100.59-first-6000-fixes.igc";
  const std::string out = tmp.path() + "/phone";
  ASSERT_EQ(run_command({kUpdraft, "flight", igc, "--out", out, "--model", tmp.path() + "/q/model.pb", "--no-plots"}, nullptr,
                        &err),
            0)
      << err;
  // THEN it is read by its GNSS height as a paraglider, and says so and why, and finds climbs
  const auto score = nlohmann::json::parse(read_file(out + "/score.json"));
  EXPECT_EQ(score["reading"]["altitude"], "GNSS");
  EXPECT_EQ(score["reading"]["aircraft_class"], "paraglider");
  EXPECT_GE(score["climbs"].size(), 9u);  // the yardstick finds 12 (tests/data/real/README.md)
  const std::string md = read_file(out + "/report.md");
  EXPECT_THAT(md, HasSubstr("height: the GNSS altitude, since the pressure altitude is 0 in 6000 of 6000 fixes"));
  EXPECT_THAT(md, HasSubstr("class: paraglider: the glider type (HFGTY) 'OZONE Zeno' names 'ozone'"));
  EXPECT_THAT(err, HasSubstr("read as a paraglider (its header says so); height from the GNSS altitude"));
  // and bad logs are refused in one line naming the file and the record
  const auto bad = [&](const std::string& name, const std::string& text) {
    const std::string path = tmp.path() + "/" + name;
    std::ofstream(path) << text;
    std::string e;
    EXPECT_EQ(run_command({kUpdraft, "flight", path, "--out", tmp.path() + "/" + name + ".out", "--model",
                           tmp.path() + "/q/model.pb", "--no-plots"},
                          nullptr, &e),
              2)
        << e;
    return e;
  };
  const std::string fix = "B1024075346078N02025105EA0089600886\n";
  EXPECT_THAT(bad("nofix.igc", "HFDTE020911\n"), HasSubstr("nofix.igc: no fixes (B records)"));
  EXPECT_THAT(bad("nodate.igc", "AXXX\n" + fix), HasSubstr("nodate.igc:2: B record before the date (HFDTE)"));
  std::string backwards = "HFDTE020911\n";
  for (int s = 59; s >= 0; --s) backwards += fmt::format("B1024{:02}5346078N02025105EA0089600886\n", s);
  EXPECT_THAT(bad("backwards.igc", backwards), HasSubstr("backwards.igc:3: time runs backwards in 59 of 60 fixes"));
}

TEST(UpdraftCli, TheBenchmarkJudgesAFrozenModelOnceAndNamesItAndTheCommit) {
  // GIVEN the small manifest (tests/data/benchmark): its training experiment is trained first
  TempDir tmp;
  std::string err;
  const std::string manifest = UPDRAFT_TEST_DATA_DIR "/benchmark/manifest.textproto";
  const std::string out = tmp.path() + "/bench";
  ASSERT_EQ(run_command({kUpdraft, "benchmark", manifest, "--out", out}, nullptr, &err), 0) << err;
  // THEN benchmark.md names the model (the checkpoint trained) and the commit, every method's
  // setting chosen on validation, and every set
  const auto model = updraft::learning::load_checkpoint(tmp.path() + "/learned-small-model/model.pb");
  const std::string md = read_file(out + "/benchmark.md");
  EXPECT_THAT(md, HasSubstr("(ids " + model.model_id + ")"));
  EXPECT_THAT(md, HasSubstr("commit `"));
  EXPECT_THAT(md, ::testing::Not(HasSubstr("commit `unknown`")));
  for (const char* s : {"## Settings, chosen on the validation flights", "## gedeon", "### Closed loop, one rule for every method",
                        "## real", "## Targets"})
    EXPECT_THAT(md, HasSubstr(s));
  const auto json = nlohmann::json::parse(read_file(out + "/benchmark.json"));
  EXPECT_EQ(json["model_ids"][0], model.model_id);
  EXPECT_EQ(json["sets"]["real"]["methods"]["netto"]["thermals"], 76);  // tests/data/real/README.md
  // and the chosen model once more at tuned netto's operating point, judged on every set
  EXPECT_EQ(json["tuning"]["learned-small at netto's delay"]["settings_tried"], 256);
  EXPECT_TRUE(json["sets"]["gedeon"]["methods"].contains("learned-small at netto's delay"));
  EXPECT_THAT(md, HasSubstr("the learned detector at tuned netto's operating point"));
  // and the settings that ship, as files `updraft flight --settings` reads: the validation
  // flights' and the real validation logs' (each hand-made method's and the chosen model's)
  using updraft::detection::Method;
  const auto simulated = updraft::experiment::load_detector_settings(out + "/settings-simulated.textproto");
  const auto real = updraft::experiment::load_detector_settings(out + "/settings-real.textproto");
  EXPECT_EQ(simulated.methods.size(), 4u);
  EXPECT_EQ(real.methods.size(), 4u);
  EXPECT_EQ(simulated.find(Method::kLearned)->setting(), json["tuning"]["learned-small"]["setting"]);
  EXPECT_EQ(simulated.find(Method::kEkf)->setting(), json["tuning"]["ekf"]["setting"]);
  EXPECT_EQ(real.find(Method::kNetto)->setting(), json["sets"]["real"]["held_out"]["netto"]["setting"]);
  EXPECT_EQ(real.find(Method::kLearned)->setting(), json["sets"]["real"]["held_out"]["learned-small"]["setting"]);
  EXPECT_THAT(real.chosen_on, HasSubstr("d3p.igc"));
  EXPECT_EQ(real.find(Method::kLearned)->model_id(), model.model_id);  // refused with another model
  // and those the real validation logs chose by the real-log targets' rule
  const auto by_rule = updraft::experiment::load_detector_settings(out + "/settings-real-target.textproto");
  EXPECT_EQ(by_rule.methods.size(), 4u);
  EXPECT_EQ(by_rule.find(Method::kNetto)->setting(), json["sets"]["real"]["held_out_by_target_rule"]["netto"]["setting"]);
  EXPECT_EQ(by_rule.find(Method::kLearned)->setting(), json["sets"]["real"]["held_out_by_target_rule"]["learned-small"]["setting"]);
  EXPECT_THAT(by_rule.chosen_on, HasSubstr("the real-log targets' rule"));
  EXPECT_THAT(md, HasSubstr("picking by the real-log targets' own rule"));
  // and a manifest whose set is its training source flown from its seed is refused in one line
  const std::string bad = tmp.path() + "/bad.textproto";
  std::ofstream(bad) << "name: \"bad\"\ntraining: \"" UPDRAFT_TEST_DATA_DIR "/benchmark/learned-small.textproto\"\n"
                        "set { name: \"again\" scenario: \"" UPDRAFT_SOURCE_DIR "/deploy/experiments/scenario-allen.textproto\" "
                        "seed: 20110315 flights { igc: false glider_type: [\"uav\"] flights: 2 } }\n";
  EXPECT_EQ(run_command({kUpdraft, "benchmark", bad, "--out", tmp.path() + "/bad", "--model",
                         tmp.path() + "/learned-small-model/model.pb"},
                        nullptr, &err),
            2);
  EXPECT_THAT(err, HasSubstr("set 'again' ("));
  EXPECT_THAT(err, HasSubstr("is also the training experiment's source 0"));
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST(UpdraftCli, ALearnedDetectorIsTrainedOnSimulatedFlightsTheSameThroughTheFarm) {
  // GIVEN the shipped detector-training experiment (4 MLP models on simulated flights)
  TempDir tmp;
  std::string err;
  const std::string learned = kPresets + "/learned.textproto";
  // WHEN it is swept in process
  ASSERT_EQ(run_command({kUpdraft, "sweep", "--in-process", learned, "--out", tmp.path() + "/a", "--no-plots"}, nullptr, &err),
            0)
      << err;
  // THEN every run was judged on the validation flights, the chosen one costs the least, and
  // model.pb is that run's model with its thresholds
  updraft::results::SweepResults results;
  ASSERT_TRUE(results.ParseFromString(read_file(tmp.path() + "/a/results.pb")));
  const auto& l = results.learned();
  ASSERT_EQ(l.run_size(), 4);
  EXPECT_EQ(results.alpha_size(), 0);
  EXPECT_GT(l.validation_hours(), 1.0);
  EXPECT_GT(l.validation_encounters(), 10u);
  std::uint32_t cheapest = 0;
  for (int i = 0; i < l.run_size(); ++i) {
    const auto& r = l.run(i);
    EXPECT_EQ(r.run_index(), static_cast<std::uint32_t>(i));
    // Far better than a detector that never says "rising", which would miss every core:
    // 300 s each (the experiment's miss cost) over the validation hours.
    const double never_s_per_h = 300.0 * l.validation_encounters() / l.validation_hours();
    EXPECT_LT(r.cost_s_per_hour(), never_s_per_h / 2) << i;
    EXPECT_GT(r.cost_s_per_hour(), 0.0);
    EXPECT_LT(r.missed_fraction(), 0.5) << i;
    if (r.cost_s_per_hour() < l.run(static_cast<int>(cheapest)).cost_s_per_hour()) cheapest = static_cast<std::uint32_t>(i);
  }
  EXPECT_EQ(l.chosen_run(), cheapest);
  EXPECT_NE(l.run(0).loss(), l.run(1).loss()) << "the runs are different models";
  const auto model = updraft::learning::load_checkpoint(tmp.path() + "/a/model.pb");
  ASSERT_TRUE(model.detector);
  EXPECT_EQ(model.detector->kind, updraft::learning::DetectorKind::kMlp);
  EXPECT_EQ(model.detector->mlp->hidden(), 12);
  EXPECT_EQ(model.provenance.run_index, cheapest);
  EXPECT_EQ(model.detector->rising_on, l.run(static_cast<int>(cheapest)).rising_on());
  EXPECT_EQ(model.detector->rising_off, l.run(static_cast<int>(cheapest)).rising_off());
  EXPECT_THAT(read_file(tmp.path() + "/a/report.md"), HasSubstr(fmt::format("| {} (chosen) |", cheapest)));

  // WHEN the same experiment runs through the farm: 2 workers, every run over DDS
  ASSERT_EQ(run_command({kUpdraft, "run", learned, "--workers", "2", "--domain", "211", "--out", tmp.path() + "/b",
                         "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // THEN the results and the model are the same bytes
  EXPECT_EQ(read_file(tmp.path() + "/a/results.pb"), read_file(tmp.path() + "/b/results.pb"));
  EXPECT_EQ(read_file(tmp.path() + "/a/model.pb"), read_file(tmp.path() + "/b/model.pb"));

  // WHEN the model runs on the real flight beside the hand-made detectors
  const std::string out = tmp.path() + "/flight";
  ASSERT_EQ(run_command({kUpdraft, "flight", UPDRAFT_SOURCE_DIR "/deploy/flights/olsztyn.igc", "--learned-model",
                         tmp.path() + "/a/model.pb", "--out", out, "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // THEN it calls most of the pilot's climbs before the circling starts, and says "rising"
  // in only part of the flight, like the netto variometer it learned from
  const auto score = nlohmann::json::parse(read_file(out + "/score.json"));
  const auto& m = score["methods"]["learned"];
  const int climbs = static_cast<int>(score["climbs"].size());
  EXPECT_GE(m["climbs_called"].get<int>(), climbs * 3 / 4);
  EXPECT_GT(m["median_lead_s"].get<double>(), 0.0);
  EXPECT_GT(m["rising_fraction_of_calls"].get<double>(), 0.2);
  EXPECT_LT(m["rising_fraction_of_calls"].get<double>(), 0.8);
  EXPECT_THAT(m["id"].get<std::string>(), HasSubstr(model.model_id));
}

TEST(UpdraftCli, ALearnedDetectorStudyKeepsTheBestVariantsModel) {
  // GIVEN a study of three models of the learned detector
  TempDir tmp;
  std::string err;
  const std::string out = tmp.path() + "/study";
  // WHEN it runs through the farm, its three variants as one sweep (a farm that aggregated a
  // learned variant's one alpha as it finished, with others still running, crashed here)
  ASSERT_EQ(run_command({kUpdraft, "study", UPDRAFT_TEST_DATA_DIR "/studies/learned-tiny.textproto", "--out", out,
                         "--workers", "2", "--domain", "212", "--no-plots"},
                        nullptr, &err),
            0)
      << err;
  // THEN the study's model is the model of the variant whose chosen run costs the least
  std::string best;
  double least = 1e300;
  for (const char* v : {"base", "neuron", "conv"}) {
    updraft::results::SweepResults r;
    ASSERT_TRUE(r.ParseFromString(read_file(out + "/" + v + "/results.pb"))) << v;
    const double cost = r.learned().run(static_cast<int>(r.learned().chosen_run())).cost_s_per_hour();
    if (cost < least) {
      least = cost;
      best = v;
    }
  }
  EXPECT_EQ(read_file(out + "/model.pb"), read_file(out + "/" + best + "/model.pb"));
  const auto j = nlohmann::json::parse(read_file(out + "/study.json"));
  EXPECT_EQ(j["best"], best);
  EXPECT_THAT(read_file(out + "/study.md"), HasSubstr(fmt::format("Best: **{}**", best)));
  const auto conv = updraft::learning::load_checkpoint(out + "/conv/model.pb");
  ASSERT_TRUE(conv.detector);
  EXPECT_EQ(conv.detector->kind, updraft::learning::DetectorKind::kConv);
  EXPECT_EQ(conv.detector->conv->filters(), 3u);
}
