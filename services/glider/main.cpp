// updraft-glider: flies through the air samples (steady glide and sensor models) and
// publishes what the aircraft measures, into the requesting worker's partition. It never
// forwards the air's truth.
#include <spdlog/spdlog.h>

#include <map>
#include <memory>

#include "dds/pubsub.h"
#include "dds/service.h"
#include "dds/wire.h"

namespace {

namespace dds = updraft::dds;
namespace msg = updraft::msg;
namespace experiment = updraft::experiment;
namespace physics = updraft::physics;
using namespace std::chrono_literals;

class Glider {
 public:
  explicit Glider(dds::ServiceContext& ctx)
      : ctx_(ctx), air_(ctx.participant, [this](const msg::AirBatch& b, const auto& info) { on_air(b, info); }) {}

  int run() {
    inbox_.serve([this](const msg::AirBatch& b) { fly(b); });
    spdlog::info("flew {} air batches, dropped {}", flown_, drops_.total());
    return 0;
  }

 private:
  /// The writer into a worker's partition, made on first use.
  dds::Writer<msg::FlightStateBatch>& writer_for(const std::string& requester) {
    auto& w = writers_[requester];
    if (!w) w = std::make_unique<dds::Writer<msg::FlightStateBatch>>(ctx_.participant, std::vector{dds::worker_partition(requester)});
    return *w;
  }

  void on_air(const msg::AirBatch& b, const eprosima::fastdds::dds::SampleInfo& info) {
    if (auto why = dds::check(b, ctx_.spec, ctx_.sweep_id)) {
      if (drops_.drop(dds::writer_id(info))) spdlog::warn("dropped an air batch from writer {}: {}", dds::writer_id(info), *why);
      return;
    }
    inbox_.push(b);
  }

  void fly(const msg::AirBatch& b) {
    const experiment::RunKey key{b.alpha_index(), b.run_index()};
    const experiment::AirSet air{b.vertical_air_m_s(), b.horizontal_air_m_s()};
    const auto measured = experiment::fly(ctx_.spec, key, dds::dataset_of(b.dataset()), air);
    msg::FlightStateBatch out;
    out.sweep_id(ctx_.sweep_id);
    out.requester(b.requester());
    out.request_id(b.request_id());
    out.alpha_index(b.alpha_index());
    out.run_index(b.run_index());
    out.dataset(b.dataset());
    out.window(ctx_.spec.features.window);
    dds::fill_states(out, measured);
    if (!writer_for(b.requester()).write(out)) {
      spdlog::warn("flight states for request {} of {} not written (reader lagging)", b.request_id(), b.requester());
      return;
    }
    ++flown_;
  }

  dds::ServiceContext& ctx_;
  dds::DropLog drops_{"air batches"};
  std::uint64_t flown_ = 0;
  dds::Inbox<msg::AirBatch> inbox_{ctx_.stop};
  std::map<std::string, std::unique_ptr<dds::Writer<msg::FlightStateBatch>>> writers_;
  dds::Reader<msg::AirBatch> air_;  // last: destroyed first
};

}  // namespace

int main(int argc, char** argv) {
  updraft::dds::ServiceOptions options;
  CLI::App app{"updraft-glider: steady glide and sensors, air samples in, flight states out"};
  updraft::dds::add_service_options(app, options);
  CLI11_PARSE(app, argc, argv);
  return updraft::dds::run_service("updraft-glider", options,
                                   [](updraft::dds::ServiceContext& ctx) { return Glider(ctx).run(); });
}
