#pragma once
/// The benchmark's report (`updraft benchmark`): benchmark.md and benchmark.json, naming the
/// frozen model, the commit and the manifest, every method's settings as chosen on the
/// validation flights, each held-out set's scores with the paired intervals, and the targets.

#include <string>
#include <vector>

#include "experiment/benchmark.h"

namespace updraft::report {

struct BenchmarkProvenance {
  std::string manifest;
  std::vector<std::string> model_paths;  ///< per candidate
  std::string commit;
};

/// Writes benchmark.md and benchmark.json into `dir`, and the settings that ship as settings files
/// (settings-simulated.textproto; settings-real.textproto where a real set has validation logs).
void write_benchmark_report(const experiment::BenchmarkSpec& spec, const experiment::BenchmarkResult& result,
                            const BenchmarkProvenance& provenance, const std::string& dir);

}  // namespace updraft::report
