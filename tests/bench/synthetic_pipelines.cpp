// Synthetic pipelines for the coordinator-ceiling benchmark (scripts/bench-farm): each is an
// atmosphere, a glider and a worker (three DDS participants, so three instances, with
// presence and liveliness like the real ones) that answer every work order at once with
// stored results, so that the farm, not the work, is what limits the rate.
// Usage: synthetic_pipelines EXPERIMENT [--domain D] [--pipelines N]
#include <spdlog/spdlog.h>

#include <cmath>
#include <map>
#include <memory>

#include "dds/presence.h"
#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"
#include "pipeline/service.h"
#include "pipeline/wire.h"

namespace {

namespace dds = updraft::dds;
namespace pipeline = updraft::pipeline;
namespace sweep = updraft::sweep;
namespace farm = updraft::farm;

class Pipeline {
 public:
  using Inbox = dds::Inbox<sweep::WorkOrder>;
  Pipeline(int domain, const std::string& qos, const updraft::experiment::ExperimentSpec& spec, const std::string& sweep_id,
           int index, Inbox& inbox)
      : spec_(spec),
        sweep_id_(sweep_id),
        inbox_(inbox),
        atmosphere_(domain, qos, fmt::format("synthetic-atmosphere-{}", index)),
        glider_(domain, qos, fmt::format("synthetic-glider-{}", index)),
        worker_(domain, qos, fmt::format("synthetic-worker-{}", index)),
        a_presence_(atmosphere_, farm::Role::kAtmosphere, fmt::format("synthetic-atmosphere-{}", index), sweep_id),
        g_presence_(glider_, farm::Role::kGlider, fmt::format("synthetic-glider-{}", index), sweep_id),
        w_presence_(worker_, farm::Role::kWorker, fmt::format("synthetic-worker-{}", index), sweep_id, 8),
        results_(worker_, "farm"),
        orders_(
            atmosphere_, [this](const sweep::WorkOrder& o, const auto&) { inbox_.push(o); },
            {dds::partition_of("atmosphere", atmosphere_.instance())}) {
    // Stored results: one plausible output curve per alpha.
    for (std::size_t a = 0; a < spec.alpha_deg.size(); ++a) {
      std::vector<double> y;
      for (double w : spec.w_eval_m_s) y.push_back(std::tanh(3.0 * (w - 0.01 * static_cast<double>(a))));
      stored_.push_back(std::move(y));
    }
  }

  void assert_alive() {
    a_presence_.assert_alive();
    g_presence_.assert_alive();
    w_presence_.assert_alive();
  }
  const std::string& worker_instance() const { return w_presence_.self().instance; }

  /// Answers an order routed to this pipeline's worker (the farm picks the route's
  /// atmosphere and glider among all, so an order may have come through another pipeline).
  void answer(const sweep::WorkOrder& o) {
    {
      sweep::RunResults r;
      r.sweep_id(sweep_id_);
      r.route(o.route());
      r.order_id(o.order_id());
      r.runs(o.runs());
      r.grid_points(static_cast<std::uint32_t>(spec_.w_eval_m_s.size()));
      r.outputs().reserve(o.runs().size() * spec_.w_eval_m_s.size());
      for (const auto& run : o.runs()) {
        const auto& y = stored_[run.alpha_index()];
        r.outputs().insert(r.outputs().end(), y.begin(), y.end());
      }
      results_.write(o.route().farm(), r);
      answered_ += o.runs().size();
    }
  }
  std::uint64_t answered() const { return answered_; }

 private:
  const updraft::experiment::ExperimentSpec& spec_;
  const std::string sweep_id_;
  Inbox& inbox_;
  std::vector<std::vector<double>> stored_;
  std::uint64_t answered_ = 0;
  dds::Participant atmosphere_;
  dds::Participant glider_;
  dds::Participant worker_;
  dds::Presence a_presence_;
  dds::Presence g_presence_;
  dds::Presence w_presence_;
  dds::RoutedWriter<sweep::RunResults> results_;
  dds::Reader<sweep::WorkOrder> orders_;  // last: destroyed first
};

}  // namespace

namespace udds = updraft::dds;

int main(int argc, char** argv) {
  udds::ServiceOptions options;
  unsigned pipelines = 2;
  CLI::App app{"synthetic_pipelines: atmosphere + glider + worker triples that answer orders with stored results"};
  udds::add_service_options(app, options);
  app.add_option("--pipelines", pipelines, "synthetic pipelines")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (!udds::one_experiment(options, "synthetic_pipelines")) return 2;
  spdlog::set_level(spdlog::level::warn);
  try {
    udds::StopSignal stop;
    const auto spec = updraft::experiment::load_experiment(options.experiments.front());
    const std::string sweep_id = updraft::pipeline::sweep_id_of(spec);
    const int domain = udds::resolve_domain_id(options.domain);
    const std::string qos = udds::resolve_profiles_file(options.qos);
    Pipeline::Inbox inbox(stop);
    std::vector<std::unique_ptr<Pipeline>> all;
    std::map<std::string, Pipeline*> by_worker;
    for (unsigned i = 0; i < pipelines; ++i) {
      all.push_back(std::make_unique<Pipeline>(domain, qos, spec, sweep_id, i, inbox));
      by_worker[all.back()->worker_instance()] = all.back().get();
    }
    inbox.serve(
        [&](const sweep::WorkOrder& o) {
          if (auto it = by_worker.find(o.route().worker()); it != by_worker.end()) it->second->answer(o);
        },
        [&] {
          for (auto& p : all) p->assert_alive();
        },
        std::chrono::milliseconds(50));
    std::uint64_t total = 0;
    for (auto& p : all) total += p->answered();
    std::printf("synthetic_pipelines: answered %llu runs\n", static_cast<unsigned long long>(total));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "synthetic_pipelines: %s\n", e.what());
    return 1;
  }
}
