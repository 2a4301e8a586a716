// updraft-worker: trains and evaluates the runs that reach it (a pipeline::Stage of
// pipeline::WorkerTraining). The glider pushes each order's flight states (with the teacher
// values) into this instance's partition; a farm::WorkerBook holds the orders until their
// control sets are in; results go to the farm of each order's route. The worker asks for
// nothing and joins nothing.
#include "dds/service.h"
#include "pipeline/service.h"
#include "pipeline/stages.h"

namespace {

struct WorkerOptions {
  unsigned lanes = updraft::experiment::kDefaultLanes;
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  WorkerOptions worker;
  CLI::App app{"updraft-worker: trains and evaluates the runs routed to it"};
  updraft::dds::add_service_options(app, options);
  app.add_option("--lanes", worker.lanes, "runs trained together (orders come in multiples of it)")
      ->capture_default_str()
      ->check(CLI::Range(1u, 4096u));
  CLI11_PARSE(app, argc, argv);
  updraft::dds::exit_fast(updraft::pipeline::run_service("updraft-worker", options,
                                   [&](updraft::pipeline::ServiceContext& ctx) {
                                     updraft::pipeline::WorkerTraining training(ctx.plan, ctx.instance, worker.lanes);
                                     return updraft::pipeline::Stage(ctx, training.spec()).run();
                                   }));
}
