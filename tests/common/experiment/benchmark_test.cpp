// The benchmark held out by construction (experiment/benchmark.h): a manifest that overlaps its
// training is refused, every method is tuned on the validation flights alone, and each set is
// judged on flights of its own.
#include "experiment/benchmark.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <optional>
#include <set>

#include "experiment/learned.h"
#include "flightlog/reading.h"
#include "support/subprocess.h"
#include "util/error.h"

using namespace updraft;
using namespace updraft::experiment;
using ::testing::HasSubstr;

namespace {

const std::string kDir = UPDRAFT_TEST_DATA_DIR "/benchmark";

std::string refusal(const std::string& text) {
  updraft::test::TempDir tmp;
  const std::string path = tmp.path() + "/m.textproto";
  std::ofstream(path) << text;
  try {
    load_benchmark(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

/// A manifest beside the small training experiment, its sets as given.
std::string manifest(const std::string& sets) {
  return "name: \"m\"\ntraining: \"" + kDir + "/learned-small.textproto\"\n" + sets;
}

const std::string kAllen = UPDRAFT_SOURCE_DIR "/deploy/experiments/scenario-allen.textproto";

/// The small benchmark run once for the tests below, with the small experiment's own model.
struct Run {
  BenchmarkSpec spec;
  learning::Model model;
  BenchmarkResult result;
};
const Run& small_run() {
  static const Run r = [] {
    Run run{load_benchmark(kDir + "/manifest.textproto"), {}, {}};
    const auto outcome = finish_learned(run.spec.training, [&] {
      std::vector<std::vector<double>> outputs;
      for (std::uint32_t i = 0; i < run.spec.training.runs(); ++i) outputs.push_back(learned_run(run.spec.training, i));
      return outputs;
    }());
    run.model.model_id = "m-test";
    run.model.detector = outcome.model;
    run.result = run_benchmark(run.spec, {{"learned", run.model}});
    return run;
  }();
  return r;
}

/// The search grid's setting (a: the threshold step; second: the hysteresis step, or the
/// EKF's McCready setting), written out by hand as the tests' own reading of the grid.
detection::DetectorOptions grid_setting(const detection::DetectorOptions& base, int a, std::size_t second, double confirm_s) {
  const bool learned = base.method == detection::Method::kLearned, ekf = base.method == detection::Method::kEkf;
  auto o = base;
  const double on = (learned ? kOutputFirstOn : kNettoFirstOn_m_s) + a / 10.0;
  const double off = std::max(learned ? kOutputFloor : -1e9, on - kHysteresis[second]);
  if (ekf) {
    o.ekf.trigger_m_s = a / 10.0;
    o.ekf.mccready_m_s = kEkfMcCready_m_s[second];
  } else if (learned) {
    o.model->detector->rising_on = on;
    o.model->detector->rising_off = off;
  } else {
    o.netto.threshold_m_s = o.locator.netto.threshold_m_s = on;
    o.netto.off_m_s = o.locator.netto.off_m_s = off;
  }
  o.confirm_s = confirm_s;
  return o;
}

}  // namespace

TEST(BenchmarkManifest, ASetThatIsATrainingSourceFlownFromItsSeedIsRefusedNamingBoth) {
  // The small training experiment's source is scenario-allen, its seed 20110315.
  EXPECT_THAT(refusal(manifest("set { name: \"again\" scenario: \"" + kAllen +
                               "\" seed: 20110315 flights { igc: false glider_type: [\"uav\"] flights: 2 } }")),
              HasSubstr("set 'again' (" + kAllen + ", seed 20110315) is also the training experiment's source 0"));
  // With a seed of its own it is held out.
  EXPECT_EQ(refusal(manifest("set { name: \"fresh\" scenario: \"" + kAllen +
                             "\" seed: 3 flights { igc: false glider_type: [\"uav\"] flights: 2 } }")),
            "no error");
}

TEST(BenchmarkManifest, BadManifestsAreOneLineNamingTheFieldAndTheFile) {
  const std::string set = "flights { igc: false glider_type: [\"uav\"] flights: 2 }";
  EXPECT_THAT(refusal(manifest("set { name: \"a\" scenario: \"" + kAllen + "\" " + set + " }")),
              HasSubstr("set[0].seed: missing; a held-out set draws its flights from a seed of its own"));
  EXPECT_THAT(refusal(manifest("set { name: \"a\" scenario: \"" + kAllen + "\" seed: 1 " + set + " } set { name: \"a\" scenario: \"" +
                               kAllen + "\" seed: 2 " + set + " }")),
              HasSubstr("set[1].name: 'a' names two sets"));
  EXPECT_THAT(refusal(manifest("set { name: \"a\" scenario: \"" + kAllen + "\" seed: 1 " + set + " } set { name: \"b\" scenario: \"" +
                               kAllen + "\" seed: 1 " + set + " }")),
              HasSubstr("sets 'a' and 'b' are the same flights"));
  EXPECT_THAT(refusal(manifest("set { name: \"a\" scenario: \"" + kAllen +
                               "\" seed: 1 flights { igc: false glider_type: [\"zeppelin\"] flights: 2 } }")),
              HasSubstr("set[0].flights.glider_type: glider type 'zeppelin': unknown"));
  EXPECT_THAT(refusal(manifest("set { name: \"a\" scenario: \"" + kAllen + "\" seed: 1 overrides: \"live { nonsense: 1 }\" " + set + " }")),
              HasSubstr("set[0].overrides:"));
  EXPECT_THAT(refusal(manifest("set { name: \"a\" real_flights: \"/no/such/folder\" }")), HasSubstr("is not a folder"));
  // ... unless the set may be left out, which it then is, and says so.
  EXPECT_EQ(refusal(manifest("set { name: \"a\" real_flights: \"/no/such/folder\" skip_if_missing: true }")), "no error");
  EXPECT_THAT(refusal("name: \"m\"\ntraining: \"" + kAllen + "\"\nset { name: \"a\" real_flights: \"" + kDir + "\" }"),
              HasSubstr("trains no detector"));
  EXPECT_THAT(refusal(manifest("")), HasSubstr("set: missing; at least one held-out set"));
  const std::string logs = UPDRAFT_TEST_DATA_DIR "/real";
  EXPECT_THAT(refusal(manifest("set { name: \"r\" real_flights: \"" + logs + "\" validation_logs: [\"tri.igc\", \"nope.igc\"] }")),
              HasSubstr("set[0].validation_logs[1]: 'nope.igc' is no .igc file of '" + logs + "'"));
  EXPECT_THAT(refusal(manifest("set { name: \"r\" real_flights: \"" + logs + "\" validation_logs: [\"tri.igc\", \"tri.igc\"] }")),
              HasSubstr("set[0].validation_logs[1]: 'tri.igc' is named twice"));
}

TEST(BenchmarkManifest, ARealSetsValidationLogsAreTakenOutOfTheLogsItJudges) {
  const std::string logs = UPDRAFT_TEST_DATA_DIR "/real";
  updraft::test::TempDir tmp;
  const std::string path = tmp.path() + "/m.textproto";
  std::ofstream(path) << manifest("set { name: \"r\" real_flights: \"" + logs +
                                  "\" validation_logs: [\"tri.igc\", \"d3p.igc\"] }");
  const auto spec = load_benchmark(path);
  ASSERT_EQ(spec.sets.size(), 1u);
  EXPECT_EQ(spec.sets[0].validation_logs, (std::vector<std::string>{logs + "/tri.igc", logs + "/d3p.igc"}));
  EXPECT_EQ(spec.sets[0].real_logs.size(), 6u);
  for (const auto& l : spec.sets[0].real_logs) EXPECT_THAT(l, ::testing::Not(::testing::AnyOf(HasSubstr("tri"), HasSubstr("d3p"))));
  // Every log a validation log: nothing left to judge.
  std::string all;
  for (const char* name : {"MurphyJ-2022-03-26.igc", "bigflat-first-7000-fixes.igc", "d3p.igc",
                           "flat-xcontest-100.59-first-6000-fixes.igc", "napret.igc", "out-and-return-record-first-7000-fixes.igc",
                           "skytraxx21-2023-04-15.igc", "tri.igc"})
    all += std::string(all.empty() ? "" : ", ") + "\"" + name + "\"";
  EXPECT_THAT(refusal(manifest("set { name: \"r\" real_flights: \"" + logs + "\" validation_logs: [" + all + "] }")),
              HasSubstr("every log of '" + logs + "' is a validation log; none is left to judge"));
}

TEST(Benchmark, EveryMethodIsTunedOnTheValidationFlightsAloneAndTheLearnedOneKeepsItsOwnThresholds) {
  const auto& r = small_run();
  ASSERT_EQ(r.result.labels, (std::vector<std::string>{"netto", "locator", "ekf", "learned", "learned at netto's delay"}));
  // The same search for each (16 x 4 x 4 settings), on the training experiment's validation flights.
  for (const auto& t : r.result.tunings) EXPECT_EQ(t.settings_tried, 256u);
  EXPECT_EQ(r.result.validation_flights, 3u);
  // Tuned again there without a confirmation (as its training searches), the learned model's
  // thresholds are the ones its training chose on them; the search with one costs no more.
  const auto data = learned_data(r.spec.training);
  const auto& tuned = r.result.tunings[3];
  std::vector<FlightScores> scores;
  for (auto& run : run_detector(tuned.options, data->validation_flights)) scores.push_back(std::move(run.scores));
  auto search = kOutputSearch;
  search.confirm = false;
  const auto unconfirmed = best_thresholds(scores, search, learned_costs(r.spec.training));
  EXPECT_EQ(unconfirmed.confirm_s, 0.0);
  EXPECT_EQ(unconfirmed.on, r.model.detector->rising_on);
  EXPECT_EQ(unconfirmed.off, r.model.detector->rising_off);
  EXPECT_LE(tuned.judged.cost, unconfirmed.judged.cost);
  // And each tuning is the least cost of its search: the netto setting found costs no more on
  // the validation flights than netto's defaults do.
  std::vector<FlightCalls> defaults;
  detection::DetectorOptions netto;
  netto.method = detection::Method::kNetto;
  for (auto& run : run_detector(netto, data->validation_flights)) defaults.push_back(std::move(run.calls));
  EXPECT_LE(r.result.tunings[0].judged.cost, judge_calls(defaults, learned_costs(r.spec.training)).cost);
}

TEST(Benchmark, EachSetIsJudgedOnFlightsOfItsOwnWithPairedDifferencesFromItsBestHandMadeMethod) {
  const auto& r = small_run();
  ASSERT_EQ(r.result.sets.size(), 2u);
  const auto& sim = r.result.sets[0];
  EXPECT_EQ(sim.flights, 4u);
  ASSERT_EQ(sim.methods.size(), 5u);
  const auto& best = sim.methods[sim.best_hand_made];
  EXPECT_TRUE(best.hand_made);
  for (const auto& m : sim.methods) {
    EXPECT_EQ(m.per_flight.size(), 4u) << m.label;
    if (m.hand_made) {
      EXPECT_GE(m.judged.cost, best.judged.cost) << m.label;
    }
    // The paired difference's value is the pooled difference.
    EXPECT_NEAR(m.cost_diff.value, m.judged.cost - best.judged.cost, 1e-6 * std::max(1.0, best.judged.cost)) << m.label;
    ASSERT_TRUE(m.common && m.own) << m.label;
    EXPECT_EQ(m.common->flights, 4u);
  }
  // The best against itself: no difference at all.
  EXPECT_EQ(best.cost_diff.lo, 0.0);
  EXPECT_EQ(best.cost_diff.hi, 0.0);
  // Netto and the locator call alike; under the one closed-loop rule they fly alike too.
  EXPECT_EQ(sim.methods[0].judged.cost, sim.methods[1].judged.cost);
  EXPECT_EQ(sim.methods[0].common->altitude_gain_m_per_h, sim.methods[1].common->altitude_gain_m_per_h);
}

TEST(Benchmark, RealLogsAreReadAsUpdraftFlightReadsThemAndScoredByTheYardstick) {
  const auto& r = small_run();
  const auto& real = r.result.sets[1];
  EXPECT_TRUE(real.real);
  EXPECT_EQ(real.flights, 8u);  // tests/data/real: its validation logs too, with the simulated flights' settings
  EXPECT_EQ(real.held_out_flights, 6u);
  // The netto method's figures are the yardstick's on each log, summed.
  std::size_t thermals = 0, called = 0, starts = 0;
  auto every = r.spec.sets[1].real_logs;
  every.insert(every.end(), r.spec.sets[1].validation_logs.begin(), r.spec.sets[1].validation_logs.end());
  for (const auto& path : every) {
    const auto f = flightlog::read_igc(path);
    const auto reading = flightlog::read_flight(f);
    auto d = detection::make_detector(r.result.tunings[0].options, reading.polar.polar);
    std::vector<flightlog::CallAt> calls;
    for (const auto& o : reading.track.observations)
      if (const auto c = d->observe(o)) calls.push_back({o.t_s, c->verdict});
    const auto y = flightlog::yardstick_score(f, calls);
    thermals += y.thermals;
    called += y.called;
    starts += y.false_starts;
  }
  EXPECT_EQ(real.methods[0].real.thermals, thermals);
  EXPECT_EQ(real.methods[0].real.called, called);
  EXPECT_EQ(real.methods[0].real.false_starts, starts);
  EXPECT_EQ(thermals, 7u + 15 + 20 + 12 + 7 + 11 + 2 + 2);  // tests/data/real/README.md
}

TEST(Benchmark, ARealSetsSettingsAreChosenOnItsValidationLogsAloneAndJudgedOnceOnTheOthers) {
  const auto& r = small_run();
  const auto& spec = r.spec.sets[1];
  const auto& real = r.result.sets[1];
  EXPECT_EQ(real.validation_logs, (std::vector<std::string>{"d3p.igc", "skytraxx21-2023-04-15.igc"}));
  const auto validation = read_real_logs(spec.validation_logs);
  const auto held_out = read_real_logs(spec.real_logs);
  const auto costs = learned_costs(r.spec.training);
  for (std::size_t m = 0; m < real.methods.size(); ++m) {
    const auto& bm = real.methods[m];
    ASSERT_TRUE(bm.real_tuning) << bm.label;
    EXPECT_EQ(bm.real_tuning->settings_tried, 256u) << bm.label;
    // The search re-reads one run's scores for each setting: what it found is what the
    // detector with that setting calls on the validation logs.
    const auto again = judge_on_real(bm.real_tuning->options, validation, costs);
    EXPECT_NEAR(again.cost, bm.real_tuning->judged.cost, 1e-9) << bm.label;
    EXPECT_EQ(again.score.false_starts, bm.real_tuning->judged.score.false_starts) << bm.label;
    // No worse there than the simulated flights' settings (a setting of its grid).
    EXPECT_LE(bm.real_tuning->judged.cost, judge_on_real(r.result.tunings[m].options, validation, costs).cost) << bm.label;
    // Judged on the other logs alone, with each setting.
    const auto tuned = judge_on_real(bm.real_tuning->options, held_out, costs);
    EXPECT_EQ(bm.real_tuned.score.false_starts, tuned.score.false_starts) << bm.label;
    EXPECT_EQ(bm.real_tuned.score.called, tuned.score.called) << bm.label;
    const auto untuned = judge_on_real(r.result.tunings[m].options, held_out, costs);
    EXPECT_EQ(bm.real_untuned.score.false_starts, untuned.score.false_starts) << bm.label;
    EXPECT_NEAR(bm.real_tuned.hours, real.held_out_hours, 1e-9) << bm.label;
  }
}

TEST(Benchmark, ARealSearchCostsEachSettingAsItsDetectorCallsWithIt) {
  // The search runs each detector once and re-reads its scores for every setting (gaps and
  // each detector's own hysteresis rule included): each setting run as a detector of its own
  // costs what the search found for it, and the least of them is what it chose. On two test
  // logs (1-s and 5-s fixes), with gaps where the detectors start again (with tri.igc, a gap
  // cut where a setting was "rising": the rule that ends it there is tested).
  const auto& r = small_run();
  auto logs = read_real_logs({UPDRAFT_TEST_DATA_DIR "/real/tri.igc", UPDRAFT_TEST_DATA_DIR "/real/d3p.igc"});
  // And a gap of 2 minutes cut into each, a third of the way through.
  for (auto& log : logs) {
    auto& obs = log.reading.track.observations;
    const double from = obs.front().t_s + (obs.back().t_s - obs.front().t_s) / 3.0;
    obs.erase(std::remove_if(obs.begin(), obs.end(), [&](const auto& o) { return o.t_s > from && o.t_s < from + 120.0; }),
              obs.end());
  }
  const auto costs = learned_costs(r.spec.training);
  // The cost is the yardstick's counts at the simulated flights' costs, per hour of flight.
  const auto by_hand = [&](const RealJudged& j) {
    const auto& y = j.score;
    return (costs.false_alarm_s * static_cast<double>(y.false_starts) +
            costs.miss_s * (static_cast<double>(y.thermals) - static_cast<double>(y.called)) + costs.delay * y.late_sum_s +
            costs.sink * 3600.0 * y.rising_sinking_hours) /
           j.hours;
  };
  for (const std::size_t m : {std::size_t{0}, std::size_t{1}, std::size_t{2}, std::size_t{3}}) {  // netto, locator, ekf, learned
    const auto& base = r.result.tunings[m].options;
    const bool learned = base.method == detection::Method::kLearned, ekf = base.method == detection::Method::kEkf;
    // A gap mid-log, after which the detector calls again: the rule that ends "rising" there is tested.
    std::size_t gaps = 0;
    for (const auto& log : logs) {
      auto d = detection::make_detector(base, log.reading.polar.polar);
      bool called = false, missing = false;
      for (const auto& o : log.reading.track.observations) {
        const bool c = d->observe(o).has_value();
        gaps += called && missing && c;
        if (c) called = true, missing = false;
        else missing = called;
      }
    }
    EXPECT_GT(gaps, 0u) << r.result.labels[m];
    const auto tuning = tune_on_real(base, logs, costs);
    ASSERT_EQ(tuning.costs.size(), 256u);
    std::size_t k = 0, later = 0;  // settings whose calls the longest confirmation makes later: its price
    double late_unconfirmed = 0.0;
    std::optional<detection::DetectorOptions> least;
    double least_cost = std::numeric_limits<double>::infinity();
    for (int a = 0; a < kThresholdSteps; ++a)
      for (std::size_t second = 0; second < 4; ++second)  // the hysteresis step, or the EKF's McCready setting
        for (const double confirm_s : kConfirm_s) {
          const auto o = grid_setting(base, a, second, confirm_s);
          const auto own = judge_on_real(o, logs, costs);
          EXPECT_NEAR(tuning.costs[k++], own.cost, 1e-9) << r.result.labels[m] << " " << a << " " << second << " " << confirm_s;
          EXPECT_NEAR(own.cost, by_hand(own), 1e-9);
          if (own.cost < least_cost) least_cost = own.cost, least = o;
          if (confirm_s == 0.0) late_unconfirmed = own.score.late_sum_s;
          if (confirm_s == 10.0) later += own.score.late_sum_s > late_unconfirmed;
        }
    EXPECT_EQ(tuning.judged.cost, *std::min_element(tuning.costs.begin(), tuning.costs.end()));
    EXPECT_GT(std::set<double>(tuning.costs.begin(), tuning.costs.end()).size(), 128u) << "the settings tell apart";
    EXPECT_GT(later, 0u) << "a confirmation makes some calls later";
    // ... and the options it returns are those of the least-cost setting
    ASSERT_TRUE(least);
    EXPECT_EQ(tuning.options.confirm_s, least->confirm_s) << r.result.labels[m];
    if (ekf) {
      EXPECT_EQ(tuning.options.ekf.trigger_m_s, least->ekf.trigger_m_s);
      EXPECT_EQ(tuning.options.ekf.mccready_m_s, least->ekf.mccready_m_s);
    } else if (learned) {
      EXPECT_EQ(tuning.options.model->detector->rising_on, least->model->detector->rising_on);
      EXPECT_EQ(tuning.options.model->detector->rising_off, least->model->detector->rising_off);
    } else {
      EXPECT_EQ(tuning.options.netto.threshold_m_s, least->netto.threshold_m_s);
      EXPECT_EQ(tuning.options.netto.off_m_s, least->netto.off_m_s);
    }
    EXPECT_NEAR(judge_on_real(tuning.options, logs, costs).cost, tuning.judged.cost, 1e-9);
    const auto& y = tuning.judged.score;
    EXPECT_GT(y.rising_sinking_hours, 0.0);
    EXPECT_GT(y.false_starts, 0u);
  }
}

TEST(Benchmark, TheLearnedDetectorAtNettosDelayHasTheFewestFalseAlarmsOfTheSettingsAsEarlyAsNetto) {
  // The target compares false alarms "at the same or less delay": the chosen model once more,
  // its setting chosen on the validation flights among those missing no more cores than tuned
  // netto there and on average no later into one, the fewest false alarms of them.
  const auto& r = small_run();
  ASSERT_TRUE(r.result.at_netto);
  const std::size_t m = *r.result.at_netto;
  EXPECT_EQ(r.result.labels.at(m), "learned at netto's delay");
  const auto& netto = r.result.tunings[0].judged;
  const auto costs = learned_costs(r.spec.training);
  const auto data = learned_data(r.spec.training);
  const auto& at = r.result.tunings[m];
  EXPECT_LE(at.judged.missed, netto.missed);
  EXPECT_LE(at.judged.mean_delay_s, netto.mean_delay_s + 1e-9);
  // Every setting of the grid by hand, on the validation flights: the pick is the fewest
  // false alarms of those meeting netto's point (the least cost among equals).
  double least_cost = std::numeric_limits<double>::infinity();
  std::optional<Judged> fewest;
  {
    std::vector<FlightScores> scores;
    for (auto& run : run_detector(at.options, data->validation_flights)) scores.push_back(std::move(run.scores));
    for (int a = 0; a < kThresholdSteps; ++a)
      for (const double h : kHysteresis) {
        const double on = kOutputFirstOn + a / 10.0;
        const auto calls = hysteresis_calls(scores, on, std::max(kOutputFloor, on - h), OffRule::kBelow);
        for (const double c : kConfirm_s) {
          std::vector<FlightCalls> held;
          for (const auto& f : calls) held.push_back(confirmed(f, c));
          const auto j = judge_calls(held, costs);
          least_cost = std::min(least_cost, j.cost);
          if (j.missed > netto.missed || j.mean_delay_s > netto.mean_delay_s + 1e-9 ||
              j.rising_in_sink_s > netto.rising_in_sink_s + 1e-9)
            continue;
          if (!fewest || j.false_alarms < fewest->false_alarms || (j.false_alarms == fewest->false_alarms && j.cost < fewest->cost))
            fewest = j;
        }
      }
  }
  ASSERT_TRUE(fewest);
  EXPECT_TRUE(at.matched);
  EXPECT_EQ(at.judged.false_alarms, fewest->false_alarms);
  EXPECT_NEAR(at.judged.cost, fewest->cost, 1e-9);
  // Its options call what the search found: run as a detector, the same judgement.
  std::vector<FlightCalls> calls;
  for (auto& run : run_detector(at.options, data->validation_flights)) calls.push_back(std::move(run.calls));
  const auto own = judge_calls(calls, costs);
  EXPECT_EQ(own.false_alarms, at.judged.false_alarms);
  EXPECT_NEAR(own.mean_delay_s, at.judged.mean_delay_s, 1e-9);
  // A point no setting meets: the least cost, and said so.
  Judged impossible = netto;
  impossible.mean_delay_s = -1.0;
  const auto fallback = tune_method(at.options, data->validation_flights, costs, &impossible);
  EXPECT_FALSE(fallback.matched);
  EXPECT_NEAR(fallback.judged.cost, least_cost, 1e-9);
  // Each set judges it with those options, as any method.
  const auto& sim = r.result.sets[0];
  ASSERT_EQ(sim.methods.size(), r.result.labels.size());
  EXPECT_FALSE(sim.methods[m].hand_made);
  EXPECT_EQ(sim.methods[m].label, "learned at netto's delay");
}

TEST(Tuning, HysteresisEndsRisingByEachMethodsOwnRule) {
  // netto's "rising" ends at or below `off`, a learned detector's below it (as they do).
  const FlightScores f{{0, 1, 2, 3}, {0, 0, 0, 0}, {0.8, 0.2, 0.1, 0.8}};
  EXPECT_EQ(hysteresis_calls({f}, 0.5, 0.2, OffRule::kAtOrBelow)[0].rising, (std::vector<bool>{true, false, false, true}));
  EXPECT_EQ(hysteresis_calls({f}, 0.5, 0.2, OffRule::kBelow)[0].rising, (std::vector<bool>{true, true, false, true}));
}

TEST(Tuning, AtAnotherMethodsOperatingPointTheSearchPicksTheFewestFalseAlarmsNoLaterIntoACore) {
  // GIVEN a flight whose score a threshold trades false alarms for delay: four bumps of 12 s
  // in still air (scores 0.35, 0.55, 0.75, 0.82), and two cores (w 2 m/s) whose score climbs
  // 0.1 a second from 0.05 at entry, the second's no higher than 0.85. A threshold `on` calls
  // the bumps above it, and each core ceil((on - 0.05) / 0.1) s late; from 0.9 on, it misses
  // the second core.
  FlightScores f;
  const auto bump = [](double t) {
    for (const auto& [at, score] : {std::pair{50.0, 0.35}, {150.0, 0.55}, {250.0, 0.75}, {600.0, 0.82}})
      if (t >= at && t < at + 12) return score;
    return -0.5;
  };
  for (int t = 0; t < 700; ++t) {
    const bool core = (t >= 300 && t < 360) || (t >= 450 && t < 510);
    const double k = t >= 450 ? t - 450 : t - 300;
    f.t_s.push_back(t);
    f.w_true_m_s.push_back(core ? 2.0 : 0.0);
    f.score.push_back(core ? std::min(t >= 450 ? 0.85 : 1.6, 0.05 + 0.1 * k) : bump(t));
  }
  const CallCosts costs;
  // WHEN the search picks the least cost, and at an operating point 6 s into a core, no core
  // missed, and 48 s of "rising" in still air (the four bumps')
  const auto least = best_thresholds({f}, kNettoSearch, costs);
  Judged point;
  point.mean_delay_s = 6.0;
  point.rising_in_sink_s = 48.0;
  const auto picked = best_thresholds({f}, kNettoSearch, costs, &point);
  // THEN the least cost is the lowest threshold: every bump called, no delay
  EXPECT_FALSE(least.matched);
  EXPECT_NEAR(least.on, 0.0, 1e-9);
  EXPECT_EQ(least.judged.false_alarms, 4u);
  EXPECT_NEAR(least.judged.mean_delay_s, 0.0, 1e-9);
  // and at 6 s, the fewest false alarms that late: 0.6 calls the last two bumps, 6 s into each
  // core (0.7 would be 7 s late; 0.4 confirmed 2 s is 6 s late with three bumps)
  EXPECT_TRUE(picked.matched);
  EXPECT_NEAR(picked.on, 0.6, 1e-9);
  EXPECT_EQ(picked.confirm_s, 0.0);
  EXPECT_EQ(picked.judged.false_alarms, 2u);
  EXPECT_NEAR(picked.judged.mean_delay_s, 6.0, 1e-9);
  EXPECT_EQ(picked.judged.missed, 0u);
  EXPECT_GT(picked.judged.cost, least.judged.cost);
  // and at 10 s, missing none: 0.8 (one bump, 8 s late); 0.9 calls no bump, 9 s into the
  // first core, but misses the second
  point.mean_delay_s = 10.0;
  const auto later = best_thresholds({f}, kNettoSearch, costs, &point);
  EXPECT_TRUE(later.matched);
  EXPECT_NEAR(later.on, 0.8, 1e-9);
  EXPECT_EQ(later.judged.false_alarms, 1u);
  EXPECT_EQ(later.judged.missed, 0u);
  // and, a core missed allowed, that one
  point.missed = 1;
  const auto missing = best_thresholds({f}, kNettoSearch, costs, &point);
  EXPECT_EQ(missing.judged.false_alarms, 0u);
  EXPECT_EQ(missing.judged.missed, 1u);
  point.missed = 0;
  // and at 6 s with "rising" in still air unbounded, the one that never stops saying it (from
  // 0.0 until at or below -0.6): one false alarm, no delay
  point.mean_delay_s = 6.0;
  point.rising_in_sink_s = 1e9;
  const auto forever = best_thresholds({f}, kNettoSearch, costs, &point);
  EXPECT_EQ(forever.judged.false_alarms, 1u);
  EXPECT_NEAR(forever.off, -0.6, 1e-9);
  EXPECT_GT(forever.judged.rising_in_sink_s, 500.0);
  point.rising_in_sink_s = 48.0;
  // and a point no setting meets (a core missed by none, -1 s late): the least cost, said so
  point.mean_delay_s = -1.0;
  const auto none = best_thresholds({f}, kNettoSearch, costs, &point);
  EXPECT_FALSE(none.matched);
  EXPECT_EQ(none.on, least.on);
  EXPECT_EQ(none.judged.cost, least.judged.cost);
}

TEST(Benchmark, OnRealLogsTheLearnedDetectorAtNettosDelayHasTheFewestFalseStartsOfTheSettingsAsEarlyAsNetto) {
  const auto& r = small_run();
  const std::size_t m = *r.result.at_netto;
  const auto& real = r.result.sets[1];
  const auto& at = *real.methods.at(m).real_tuning;
  const auto& netto = real.methods.front().real_tuning->judged;
  const auto validation = read_real_logs(r.spec.sets[1].validation_logs);
  const auto costs = learned_costs(r.spec.training);
  const auto& base = r.result.tunings[m].options;
  const auto mean_late = [](const RealJudged& j) { return j.score.called ? j.score.late_sum_s / j.score.called : 0.0; };
  // Every setting of the grid, by hand, on the validation logs.
  std::vector<RealJudged> grid;
  for (int a = 0; a < kThresholdSteps; ++a)
    for (const double h : kHysteresis)
      for (const double c : kConfirm_s) {
        auto o = base;
        o.model->detector->rising_on = kOutputFirstOn + a / 10.0;
        o.model->detector->rising_off = std::max(kOutputFloor, o.model->detector->rising_on - h);
        o.confirm_s = c;
        grid.push_back(judge_on_real(o, validation, costs));
      }
  const auto fewest_meeting = [&](const RealJudged& point) {
    std::optional<RealJudged> fewest;
    for (const auto& j : grid) {
      if (j.score.called < point.score.called || mean_late(j) > mean_late(point) + 1e-9 ||
          j.score.rising_sinking_hours > point.score.rising_sinking_hours + 1e-12)
        continue;
      if (!fewest || j.score.false_starts < fewest->score.false_starts ||
          (j.score.false_starts == fewest->score.false_starts && j.cost < fewest->cost))
        fewest = j;
    }
    return fewest;
  };
  double least_cost = std::numeric_limits<double>::infinity();
  for (const auto& j : grid) least_cost = std::min(least_cost, j.cost);
  // Netto's real-log setting on these two logs: no learned setting calls as many as early
  // (checked), so the least cost, and the setting says so.
  if (const auto fewest = fewest_meeting(netto)) {
    EXPECT_TRUE(at.matched);
    EXPECT_EQ(at.judged.score.false_starts, fewest->score.false_starts);
  } else {
    EXPECT_FALSE(at.matched);
    EXPECT_NEAR(at.judged.cost, least_cost, 1e-9);
    EXPECT_THAT(at.setting, HasSubstr("none as early as netto's"));
  }
  // At operating points across the grid (each a setting's own judgement), the fewest false
  // starts of the settings that meet it.
  std::size_t unlike_least_cost = 0;
  for (std::size_t k = 0; k < grid.size(); k += 37) {
    const auto fewest = fewest_meeting(grid[k]);
    ASSERT_TRUE(fewest) << "a point meets itself";
    const auto picked = tune_on_real(base, validation, costs, &grid[k]);
    EXPECT_TRUE(picked.matched) << k;
    EXPECT_EQ(picked.judged.score.false_starts, fewest->score.false_starts) << k;
    EXPECT_NEAR(picked.judged.cost, fewest->cost, 1e-9) << k;
    EXPECT_LE(picked.judged.score.false_starts, grid[k].score.false_starts) << k;
    unlike_least_cost += fewest->cost > least_cost + 1e-9;
  }
  EXPECT_GT(unlike_least_cost, 0u) << "some points pick other than the least cost";
  // Judged once on the other logs with it.
  EXPECT_EQ(real.methods[m].real_tuned.score.false_starts,
            judge_on_real(at.options, read_real_logs(r.spec.sets[1].real_logs), costs).score.false_starts);
}

TEST(Benchmark, OnRealLogsTheTargetsRulePicksTheFewestFalseStartsOfTheSettingsCallingEnoughThermals) {
  // tune_on_real_to_target: among the settings calling at least the share of the thermals
  // asked, with no more logs over 80 % "rising" than allowed, the fewest false starts (the
  // least cost among equals); none such: the least cost, said so. Checked against every
  // setting of the grid judged by hand, at requirements that tell them apart, for netto, the
  // learned detector and the EKF (the search's ways: re-read scores with each one's own
  // hysteresis rule, a run per setting; the locator's are netto's).
  const auto& r = small_run();
  const auto& spec = r.spec.sets[1];
  const auto& real = r.result.sets[1];
  const auto validation = read_real_logs(spec.validation_logs);
  const auto costs = learned_costs(r.spec.training);
  std::size_t unlike_least_cost = 0, refused = 0;
  std::set<detection::Method> gridded;
  for (std::size_t m = 0; m < real.methods.size(); ++m) {
    const auto& base = r.result.tunings[m].options;
    // The benchmark's pick, for every method, is the 90 % one, judged once on the other logs.
    const auto& bm = real.methods[m];
    ASSERT_TRUE(bm.real_target_tuning) << bm.label;
    const auto at_90 = tune_on_real_to_target(base, validation, costs);
    EXPECT_EQ(bm.real_target_tuning->judged.score.false_starts, at_90.judged.score.false_starts) << bm.label;
    const auto held_out = judge_on_real(bm.real_target_tuning->options, read_real_logs(spec.real_logs), costs);
    EXPECT_EQ(bm.real_target_tuned.score.false_starts, held_out.score.false_starts) << bm.label;
    EXPECT_EQ(bm.real_target_tuned.score.called, held_out.score.called) << bm.label;
    if (!gridded.insert(base.method).second || base.method == detection::Method::kLocator) continue;  // once per kind
    std::vector<RealJudged> grid;
    for (int a = 0; a < kThresholdSteps; ++a)
      for (std::size_t second = 0; second < 4; ++second)
        for (const double c : kConfirm_s) {
          grid.push_back(judge_on_real(grid_setting(base, a, second, c), validation, costs));
        }
    double least_cost = std::numeric_limits<double>::infinity();
    for (const auto& j : grid) least_cost = std::min(least_cost, j.cost);
    for (const auto& [share, over_80] : std::vector<std::pair<double, std::size_t>>{
             {0.5, 0}, {0.9, 0}, {1.01, 0}, {0.9, 1}}) {
      const RealTarget target{share, over_80};
      std::optional<RealJudged> fewest;
      for (const auto& j : grid) {
        if (static_cast<double>(j.score.called) < share * static_cast<double>(j.score.thermals) - 1e-9 ||
            j.flights_over_80 > over_80) {
          EXPECT_FALSE(meets_target(j, target));
          continue;
        }
        EXPECT_TRUE(meets_target(j, target));
        if (!fewest || j.score.false_starts < fewest->score.false_starts ||
            (j.score.false_starts == fewest->score.false_starts && j.cost < fewest->cost))
          fewest = j;
      }
      const auto picked = tune_on_real_to_target(base, validation, costs, target);
      if (!fewest) {
        EXPECT_FALSE(picked.matched) << r.result.labels[m] << " " << share;
        EXPECT_NEAR(picked.judged.cost, least_cost, 1e-9);
        ++refused;
        continue;
      }
      EXPECT_TRUE(picked.matched) << r.result.labels[m] << " " << share;
      EXPECT_EQ(picked.judged.score.false_starts, fewest->score.false_starts) << r.result.labels[m] << " " << share;
      EXPECT_NEAR(picked.judged.cost, fewest->cost, 1e-9) << r.result.labels[m] << " " << share;
      EXPECT_GE(static_cast<double>(picked.judged.score.called), share * static_cast<double>(picked.judged.score.thermals) - 1e-9);
      // what the detector with the setting picked calls is what the search found
      EXPECT_EQ(judge_on_real(picked.options, validation, costs).score.false_starts, picked.judged.score.false_starts);
      unlike_least_cost += fewest->cost > least_cost + 1e-9;
    }
  }
  EXPECT_GT(unlike_least_cost, 0u) << "the rule picks other than the least cost somewhere";
  EXPECT_GT(refused, 0u) << "a share no setting reaches (101 %) falls back to the least cost";
}
