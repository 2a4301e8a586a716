// updraft-atmosphere: answers dataset requests with the air's truth (vertical and
// horizontal air velocity) for a run's training or control set.
#include <spdlog/spdlog.h>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"

namespace {

namespace dds = updraft::dds;
namespace msg = updraft::msg;
namespace experiment = updraft::experiment;
namespace physics = updraft::physics;
using namespace std::chrono_literals;

class Atmosphere {
 public:
  explicit Atmosphere(dds::ServiceContext& ctx)
      : ctx_(ctx),
        air_(ctx.participant),
        requests_(ctx.participant, [this](const msg::DatasetRequest& r, const auto& info) { on_request(r, info); }) {}

  int run() {
    inbox_.serve([this](const msg::DatasetRequest& r) { answer(r); });
    spdlog::info("answered {} dataset requests, dropped {}", answered_, drops_.total());
    return 0;
  }

 private:
  void on_request(const msg::DatasetRequest& r, const eprosima::fastdds::dds::SampleInfo& info) {
    if (auto why = dds::check(r, ctx_.spec, ctx_.sweep_id)) {
      if (drops_.drop(dds::writer_id(info))) spdlog::warn("dropped a dataset request from writer {}: {}", dds::writer_id(info), *why);
      return;
    }
    inbox_.push(r);
  }

  void answer(const msg::DatasetRequest& r) {
    const experiment::RunKey key{r.alpha_index(), r.run_index()};
    auto air = experiment::generate_air(ctx_.spec, key, dds::dataset_of(r.dataset()));
    msg::AirBatch batch;
    batch.sweep_id(ctx_.sweep_id);
    batch.requester(r.requester());
    batch.request_id(r.request_id());
    batch.alpha_index(r.alpha_index());
    batch.run_index(r.run_index());
    batch.dataset(r.dataset());
    batch.vertical_air_m_s(std::move(air.vertical_m_s));
    batch.horizontal_air_m_s(std::move(air.horizontal_m_s));
    if (!air_.write(batch)) {
      spdlog::warn("air batch for request {} of {} not written (readers lagging)", r.request_id(), r.requester());
      return;
    }
    ++answered_;
  }

  dds::ServiceContext& ctx_;
  dds::DropLog drops_{"dataset requests"};
  std::uint64_t answered_ = 0;
  dds::Inbox<msg::DatasetRequest> inbox_{ctx_.stop};
  dds::Writer<msg::AirBatch> air_;
  dds::Reader<msg::DatasetRequest> requests_;  // last: destroyed first, before what it uses
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  CLI::App app{"updraft-atmosphere: the air's truth for dataset requests"};
  updraft::dds::add_service_options(app, options);
  CLI11_PARSE(app, argc, argv);
  return updraft::dds::run_service("updraft-atmosphere", options,
                                   [](updraft::dds::ServiceContext& ctx) { return Atmosphere(ctx).run(); });
}
