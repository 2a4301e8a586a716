#include "study.h"

#include <google/protobuf/util/message_differencer.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "experiment/output.h"
#include "experiment/study.h"
#include "experiment/sweep.h"
#include "learning/lockstep.h"
#include "util/subprocess.h"

namespace updraft::cli {
namespace fs = std::filesystem;

namespace {

/// The results of a variant already swept into `dir` with exactly this experiment, if any:
/// a study resumes variant by variant.
std::optional<results::SweepResults> finished(const experiment::ExperimentSpec& spec, const std::string& dir) {
  std::ifstream in(dir + "/results.pb", std::ios::binary);
  if (!in) return std::nullopt;
  results::SweepResults r;
  if (!r.ParseFromIstream(&in)) return std::nullopt;
  if (!google::protobuf::util::MessageDifferencer::Equals(r.experiment(), spec.proto)) return std::nullopt;
  return r;
}

const char* yes_no(bool b) { return b ? "yes" : "no"; }

}  // namespace

int run_study(const StudyOptions& options) {
  const auto study = experiment::load_study(options.study);
  const std::string root = options.out_dir.empty() ? "out/" + study.name : options.out_dir;
  fs::create_directories(root);
  const auto isa = learning::default_isa();
  std::atomic<bool> never{false};
  struct Row {
    const experiment::StudyVariantSpec* v;
    results::SweepResults r;
    experiment::ZoneSummary z;
    bool resumed;
  };
  std::vector<Row> rows;
  for (const auto& v : study.variants) {
    const std::string dir = root + "/" + v.name;
    if (auto r = finished(v.spec, dir)) {
      spdlog::info("study {}: {} already swept, kept ({})", study.name, v.name, dir);
      rows.push_back({&v, *r, experiment::summarise_zones(v.spec, *r), true});
      continue;
    }
    spdlog::info("study {}: {} ({} runs){}{}", study.name, v.name, v.spec.total_runs(), v.overrides.empty() ? "" : ": ",
                 v.overrides);
    experiment::SweepOutputs outputs;
    experiment::run_all_in_process(v.spec, outputs, {}, never, {options.lanes, isa});
    auto outcome = experiment::finish_sweep(v.spec, outputs);
    experiment::OutputOptions o;
    o.plots = options.plots;
    o.how_computed = fmt::format("in process, variant {} of study {}", v.name, study.name);
    experiment::write_output_folder(v.spec, outcome, dir, o);
    rows.push_back({&v, outcome.results, experiment::summarise_zones(v.spec, outcome.results), false});
  }

  {
    std::ofstream csv(root + "/zones.csv");
    csv << "variant,axis,alpha_deg,width_m_s,centre_m_s,lo_m_s,hi_m_s\n";
    for (const auto& row : rows)
      for (const auto& a : row.r.alpha())
        csv << fmt::format("{},{},{},{:.4f},{:.4f},{:.4f},{:.4f}\n", row.v->name, row.v->axis, a.alpha_deg(),
                           a.zone_median().width_m_s(), a.zone_median().centre_m_s(), a.zone_median().lo_m_s(),
                           a.zone_median().hi_m_s());
  }
  nlohmann::json j;
  j["study"] = study.source;
  for (const auto& row : rows) {
    const auto& z = row.z;
    j["variants"].push_back({{"name", row.v->name},
                             {"axis", row.v->axis},
                             {"overrides", row.v->overrides},
                             {"max_width_m_s", z.max_width_m_s},
                             {"max_width_alpha_deg", z.max_alpha_deg},
                             {"spread_m_s", z.spread_m_s},
                             {"mean_centre_m_s", z.mean_centre_m_s},
                             {"mean_above_m_s", z.mean_above_m_s},
                             {"mean_below_m_s", z.mean_below_m_s},
                             {"width_near_paper", z.width_near_paper},
                             {"varies_with_alpha", z.varies_with_alpha},
                             {"asymmetric", z.asymmetric}});
  }
  std::ofstream(root + "/study.json") << j.dump(2) << "\n";

  std::ofstream md(root + "/study.md");
  md << "# Study: " << study.name << "\n\n";
  md << fmt::format("Base experiment: `{}`; each variant changes one thing (its overrides, in the experiment's "
                    "text format); each was swept in process and has its own folder here with report.md, "
                    "results.pb and plots. Zone = the median definition (where the median output over the runs is "
                    "not certain). The paper's findings, as tested here: the maximum width is within 25 % of 0.6 m/s; "
                    "the width varies with alpha by more than two grid steps; the zone is asymmetric about w = 0 "
                    "(its mean centre beyond half a grid step, or its extents above and below 0 differing by a "
                    "step).\n\n",
                    study.variants.front().spec.source);
  md << "| variant | axis | overrides | max width (m/s) at alpha | spread over alpha (m/s) | mean centre (m/s) | "
        "extent above / below 0 (m/s) | ≈ 0.6 at most | varies with alpha | asymmetric |\n";
  md << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& row : rows) {
    const auto& z = row.z;
    md << fmt::format("| {} | {} | `{}` | {:.3f} at {} deg | {:.3f} | {:+.3f} | {:.3f} / {:.3f} | {} | {} | {} |\n",
                      row.v->name, row.v->axis.empty() ? "–" : row.v->axis,
                      row.v->overrides.empty() ? "(base)" : row.v->overrides, z.max_width_m_s, z.max_alpha_deg,
                      z.spread_m_s, z.mean_centre_m_s, z.mean_above_m_s, z.mean_below_m_s, yes_no(z.width_near_paper),
                      yes_no(z.varies_with_alpha), yes_no(z.asymmetric));
  }
  auto who = [&](auto pred) {
    std::string s;
    for (const auto& row : rows)
      if (pred(row.z)) s += (s.empty() ? "" : ", ") + row.v->name;
    return s.empty() ? std::string("none of the variants") : s;
  };
  md << "\n## Which variants reproduce the paper's findings\n\n";
  md << "- maximum width ≈ 0.6 m/s: " << who([](const auto& z) { return z.width_near_paper; }) << "\n";
  md << "- width varies with alpha: " << who([](const auto& z) { return z.varies_with_alpha; }) << "\n";
  md << "- zone asymmetric about 0: " << who([](const auto& z) { return z.asymmetric; }) << "\n";
  md << "- all three at once: "
     << who([](const auto& z) { return z.width_near_paper && z.varies_with_alpha && z.asymmetric; }) << "\n";
  md << "\nFiles: `study.json`, `zones.csv` (per variant and alpha), `study.png` (zone width and centre against "
        "alpha, per variant), and one folder per variant.\n";
  md.close();

  if (options.plots) {
    SpawnOptions so;
    so.output = SpawnOptions::Output::kLogFile;
    so.log_file = root + "/plot.log";
    if (Subprocess({"/usr/bin/python3", std::string(UPDRAFT_SOURCE_DIR) + "/scripts/plot_study.py", root}, so)
            .wait(std::chrono::minutes(5)) != 0) {
      spdlog::warn("the study plot failed; see {}/plot.log", root);
    } else {
      fs::remove(root + "/plot.log");
    }
  }
  for (const auto& row : rows)
    spdlog::info("  {:18} max {:.3f} m/s, spread {:.3f}, centre {:+.3f}: 0.6 {}, varies {}, asymmetric {}",
                 row.v->name, row.z.max_width_m_s, row.z.spread_m_s, row.z.mean_centre_m_s,
                 yes_no(row.z.width_near_paper), yes_no(row.z.varies_with_alpha), yes_no(row.z.asymmetric));
  spdlog::info("study report in {}/study.md", root);
  return 0;
}

}  // namespace updraft::cli
