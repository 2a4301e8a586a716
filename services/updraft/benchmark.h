#pragma once
/// `updraft benchmark [MANIFEST] [--model M] [--out DIR]`: a frozen learned detector and the
/// hand-made methods judged once on the held-out sets of a manifest (experiment/benchmark.h),
/// every method's settings chosen on the training experiment's validation flights alone;
/// benchmark.md and benchmark.json name the model and the commit.

#include <string>
#include <vector>

namespace updraft::cli {

struct BenchmarkOptions {
  std::string manifest;
  /// Learned detectors' checkpoints, each LABEL=PATH or PATH (labelled by its file's folder);
  /// none = train the manifest's training experiment.
  std::vector<std::string> models;
  std::string out_dir;  ///< default out/benchmark-<name>
};

int run_benchmark(const BenchmarkOptions& options);

}  // namespace updraft::cli
