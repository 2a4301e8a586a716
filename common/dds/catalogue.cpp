#include "dds/catalogue.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <mutex>

#include "dds/pubsub.h"
#include "util/error.h"

namespace updraft::dds {
namespace {

template <class T>
CatalogueTopic entry(const char* name, const char* idl_stem, std::vector<std::string> partitions = {}, bool routed = false) {
  return {name, Topic<T>::kName, typename Topic<T>::PubSubType().getName(), idl_stem, Topic<T>::kProfile,
          std::move(partitions), routed};
}

std::uint64_t ns_of(const eprosima::fastrtps::rtps::Time_t& t) {
  if (t.seconds() < 0) return 0;  // invalid or before 1970: "no stamp"
  return static_cast<std::uint64_t>(t.seconds()) * 1000000000ull + t.nanosec();
}

/// The partition a sample of T is written into: live air goes to its fleet's, everything
/// else that a player may write to the default partition.
template <class T>
std::string partition_for(const T&) {
  return "";
}
template <>
std::string partition_for(const msg::LiveAirBatch& sample) {
  return "glider." + sample.fleet();
}

}  // namespace

struct RawReader::Impl {
  virtual ~Impl() = default;
  virtual int matched() const = 0;
};
struct RawWriter::Impl {
  virtual ~Impl() = default;
  virtual bool write(const std::string& cdr, std::uint64_t source_time_ns) = 0;
  virtual int matched() const = 0;
  virtual bool wait_for_readers(int count, std::chrono::milliseconds timeout) = 0;
  virtual bool wait_for_acknowledgments(std::chrono::milliseconds timeout) = 0;
};

namespace {

template <class T>
struct TypedReader : RawReader::Impl {
  TypedReader(Participant& participant, const CatalogueTopic& topic, RawReader::OnSample on_sample)
      : on_sample_(std::move(on_sample)),
        reader_(
            participant,
            [this](const T&, const eprosima::fastdds::dds::SampleInfo& info) {
              // The bytes as received: a sample that decoded, carried on in its writer's own
              // byte order and layout, not re-encoded in ours.
              on_sample_({wire_bytes_, ns_of(info.source_timestamp), writer_id(info)});
            },
            topic.partitions, {}, Topic<T>::kProfile, std::nullopt, &wire_bytes_) {}
  int matched() const override { return reader_.matched(); }
  RawReader::OnSample on_sample_;
  std::string wire_bytes_;  // the listener thread's only
  Reader<T> reader_;
};

template <class T>
struct TypedWriter : RawWriter::Impl {
  explicit TypedWriter(Participant& participant) : participant_(participant) {}
  bool write(const std::string& cdr, std::uint64_t source_time_ns) override {
    if (!decode_cdr(cdr, sample_)) return false;
    auto& writer = writers_[partition_for(sample_)];
    if (!writer) {
      const auto partition = partition_for(sample_);
      writer = std::make_unique<Writer<T>>(participant_, partition.empty() ? std::vector<std::string>{}
                                                                          : std::vector<std::string>{partition});
    }
    eprosima::fastrtps::Time_t stamp(static_cast<std::int32_t>(source_time_ns / 1000000000ull),
                                     static_cast<std::uint32_t>(source_time_ns % 1000000000ull));
    // The bytes go out as given (they decoded, so they are a sample of T): a player sends
    // what was recorded, in its writer's byte order and layout.
    GivenPayload given(cdr);
    return writer->write(sample_, stamp);
  }
  int matched() const override {
    int n = 0;
    for (const auto& [_, w] : writers_) n += w->matched();
    return n;
  }
  bool wait_for_readers(int count, std::chrono::milliseconds timeout) override {
    // Writers are made per partition on first write; before that, the default partition's.
    if (writers_.empty()) writers_[""] = std::make_unique<Writer<T>>(participant_);
    return writers_.begin()->second->wait_for_readers(count, timeout);
  }
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) override {
    bool all = true;
    for (auto& [_, w] : writers_) all = w->wait_for_acknowledgments(timeout) && all;
    return all;
  }
  Participant& participant_;
  T sample_;
  std::map<std::string, std::unique_ptr<Writer<T>>> writers_;
};

struct Factory {
  std::function<std::unique_ptr<RawReader::Impl>(Participant&, const CatalogueTopic&, RawReader::OnSample)> reader;
  std::function<std::unique_ptr<RawWriter::Impl>(Participant&)> writer;
};

template <class T>
Factory factory() {
  return {[](Participant& p, const CatalogueTopic& t, RawReader::OnSample f) -> std::unique_ptr<RawReader::Impl> {
            return std::make_unique<TypedReader<T>>(p, t, std::move(f));
          },
          [](Participant& p) -> std::unique_ptr<RawWriter::Impl> { return std::make_unique<TypedWriter<T>>(p); }};
}

const std::map<std::string, Factory>& factories() {
  static const std::map<std::string, Factory> table{
      {"updraft::msg::ThermalDetection", factory<msg::ThermalDetection>()},
      {"updraft::msg::ThermalEstimate", factory<msg::ThermalEstimate>()},
      {"updraft::msg::LiveFlightState", factory<msg::LiveFlightState>()},
      {"updraft::msg::LiveAirBatch", factory<msg::LiveAirBatch>()},
      {"updraft::msg::GliderPositionBatch", factory<msg::GliderPositionBatch>()},
      {"updraft::msg::LiveThermalField", factory<msg::LiveThermalField>()},
      {"updraft::sweep::ServiceStatus", factory<sweep::ServiceStatus>()},
      {"updraft::sweep::SweepProgress", factory<sweep::SweepProgress>()},
  };
  return table;
}

const Factory& factory_of(const CatalogueTopic& topic) {
  const auto it = factories().find(topic.type);
  if (topic.routed || it == factories().end()) {
    throw InputError(fmt::format("topic '{}' is routed to one instance's partition of a sweep; only `updraft echo` "
                                 "reads it (these carry samples: {})",
                                 topic.name, catalogue_names(false)));
  }
  return it->second;
}

}  // namespace

const std::vector<CatalogueTopic>& catalogue() {
  // Routed sweep topics go to one partition per receiving instance: a reader reads them all.
  static const std::vector<CatalogueTopic> table{
      entry<msg::ThermalDetection>("detections", "detections"),
      entry<msg::ThermalEstimate>("thermals", "detections"),
      entry<msg::LiveFlightState>("live_flight_states", "updraft"),
      entry<msg::LiveAirBatch>("live_air", "updraft", {"glider.*"}),
      entry<msg::GliderPositionBatch>("positions", "updraft"),
      entry<msg::LiveThermalField>("thermal_field", "updraft"),
      entry<sweep::ServiceStatus>("presence", "sweep"),
      entry<sweep::SweepProgress>("sweep_progress", "sweep"),
      entry<sweep::WorkOrder>("work_orders", "sweep", {"*"}, true),
      entry<sweep::AirBatch>("air_samples", "sweep", {"*"}, true),
      entry<sweep::FlightStateBatch>("flight_states", "sweep", {"*"}, true),
      entry<sweep::RunResults>("run_results", "sweep", {"*"}, true),
  };
  return table;
}

const CatalogueTopic& catalogue_topic(const std::string& name) {
  for (const auto& t : catalogue()) {
    if (t.name == name || t.topic == name) return t;
  }
  throw InputError(fmt::format("unknown topic '{}'; known: {}", name, catalogue_names()));
}

std::string catalogue_names(bool include_routed) {
  std::vector<std::string> sorted;
  for (const auto& t : catalogue()) {
    if (!t.routed || include_routed) sorted.push_back(t.name);
  }
  std::sort(sorted.begin(), sorted.end());
  std::string names;
  for (const auto& n : sorted) names += (names.empty() ? "" : ", ") + n;
  return names;
}

RawReader::RawReader(Participant& participant, const CatalogueTopic& topic, OnSample on_sample)
    : impl_(factory_of(topic).reader(participant, topic, std::move(on_sample))) {}
RawReader::~RawReader() = default;
int RawReader::matched() const { return impl_->matched(); }

RawWriter::RawWriter(Participant& participant, const CatalogueTopic& topic) : impl_(factory_of(topic).writer(participant)) {}
RawWriter::~RawWriter() = default;
bool RawWriter::write(const std::string& cdr, std::uint64_t source_time_ns) { return impl_->write(cdr, source_time_ns); }
int RawWriter::matched() const { return impl_->matched(); }
bool RawWriter::wait_for_readers(int count, std::chrono::milliseconds timeout) {
  return impl_->wait_for_readers(count, timeout);
}
bool RawWriter::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
  return impl_->wait_for_acknowledgments(timeout);
}

}  // namespace updraft::dds
