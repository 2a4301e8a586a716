#include "pipeline/service.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <fstream>
#include <optional>
#include <sstream>

#include "pipeline/wire.h"
#include "util/rng.h"

namespace updraft::pipeline {

int run_service(const std::string& name, const dds::ServiceOptions& options,
                const std::function<int(ServiceContext&)>& body) {
  std::optional<experiment::SweepPlan> plan;
  const auto load = [&](unsigned shared_runs) {
    plan.emplace(experiment::load_plan(options.experiments));
    dds::ServiceLoad loaded;
    loaded.sweep_id = sweep_id_of(*plan);
    loaded.what = fmt::format("experiment {}{} (sweep {})", plan->variant(0).name(),
                              plan->size() > 1 ? fmt::format(" and {} more", plan->size() - 1) : "", loaded.sweep_id);
    if (shared_runs > 0) {
      const auto bounds = bulk_bounds(*plan, shared_runs, loaded.sweep_id);
      spdlog::info("data-sharing on this host: air batches up to {} kB, flight states up to {} kB (orders of up to {} runs)",
                   bounds.air_bytes / 1024, bounds.flight_bytes / 1024, shared_runs);
      loaded.shared_types = {{dds::Topic<sweep::AirBatch>::kName, bounds.air_bytes},
                             {dds::Topic<sweep::FlightStateBatch>::kName, bounds.flight_bytes}};
    }
    return loaded;
  };
  return dds::run_service(name, options, load, [&](dds::ServiceContext& c) {
    ServiceContext ctx{*plan, plan->variant(0), c.sweep_id, c.participant, c.stop, c.name, c.instance};
    return body(ctx);
  });
}

std::string sweep_id_of(const experiment::ExperimentSpec& spec) {
  std::string bytes;
  spec.proto.SerializeToString(&bytes);
  std::ifstream polar(spec.polar_path, std::ios::binary);
  std::ostringstream polar_bytes;
  polar_bytes << polar.rdbuf();
  bytes += polar_bytes.str();
  return fmt::format("s-{:016x}", name_key(bytes));
}

std::string sweep_id_of(const experiment::SweepPlan& plan) {
  if (plan.size() == 1) return sweep_id_of(plan.variant(0));
  std::string bytes;
  for (std::size_t v = 0; v < plan.size(); ++v) bytes += sweep_id_of(plan.variant(v)) + "/" + plan.name(v) + "\n";
  return fmt::format("s-{:016x}", name_key(bytes));
}

}  // namespace updraft::pipeline
