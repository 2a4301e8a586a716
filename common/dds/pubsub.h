#pragma once
/// One typed RAII writer and reader over the generated DDS types, so that no service
/// repeats the participant -> topic -> publisher -> writer chain. QoS come from the
/// profile that Topic<T> names (deploy/dds/profiles.xml).

#include <fastdds/dds/core/status/LivelinessChangedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <utility>
#include <cstdint>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "dds/participant.h"
#include "dds/topics.h"

namespace updraft::dds {

/// Logs a DDS entity that could not be deleted (a destructor cannot throw; the entity then
/// lives on until its participant goes, which deletes what it contains).
void check_deleted(const eprosima::fastrtps::types::ReturnCode_t& rc, const char* what, const char* topic);

/// A printable id of the writer that sent a sample (its GUID).
inline std::string writer_id(const eprosima::fastdds::dds::SampleInfo& info) {
  std::ostringstream s;
  s << info.sample_identity.writer_guid();
  return s.str();
}

/// The process instance (participant GUID prefix, 24 hex digits) that wrote a sample.
inline std::string sender_instance(const eprosima::fastdds::dds::SampleInfo& info) {
  return instance_id(info.sample_identity.writer_guid().guidPrefix);
}

/// Seconds from a DDS time stamp (SampleInfo's source or reception timestamp).
inline double seconds_of(const eprosima::fastrtps::rtps::Time_t& t) { return static_cast<double>(t.seconds()) + 1e-9 * t.nanosec(); }

/// The process instance of a remote writer or reader named by its handle (liveliness and
/// matched statuses).
inline std::string instance_of_handle(const eprosima::fastrtps::rtps::InstanceHandle_t& handle) {
  eprosima::fastrtps::rtps::GUID_t guid;
  eprosima::fastrtps::rtps::iHandle2GUID(guid, handle);
  return instance_id(guid.guidPrefix);
}

namespace detail {
/// Set on a thread while a reader takes samples whose payloads are to be kept (see
/// Reader's `wire_bytes`): each payload taken is copied here, as it came off the wire.
inline thread_local std::string* kept_payload = nullptr;
/// Set on a thread while a writer writes a sample whose bytes were given (GivenPayload):
/// these go on the wire in place of the sample's own serialization, once (serialize takes
/// them, so a write that a reader's callback makes inside this one, as same-process
/// delivery runs readers' listeners within write(), serializes its own sample).
inline thread_local const std::string* given_payload = nullptr;

/// Logs a payload a type's code could not read: the 1st, 10th, 100th ... of each type.
void log_unreadable_payload(const std::string& type, const unsigned char* data, std::uint32_t length, const char* why);

/// Why a payload is not plain CDR (XCDR1, either byte order), the only encoding of these
/// @final types: Fast CDR 1 would read a parameter list (PL_CDR, 0x0002/0x0003) as plain
/// CDR, garbage that decodes. Null when it is.
inline const char* not_plain_cdr(const unsigned char* data, std::uint32_t length) {
  if (length < 4) return "shorter than its encapsulation header";
  if (data[0] != 0 || data[1] > 1) return "not plain CDR (0x0000 or 0x0001)";
  return nullptr;
}
}  // namespace detail

/// While it lives, a Writer's write() on this thread puts `bytes` (encapsulation header and
/// body, as RawSample::cdr) on the wire instead of serializing the sample it is given: how
/// a tool that carries samples without looking into them sends on exactly what it received.
/// The sample passed to write() must be these bytes decoded (it gives the key).
class GivenPayload {
 public:
  explicit GivenPayload(const std::string& bytes) : previous_(detail::given_payload) { detail::given_payload = &bytes; }
  explicit GivenPayload(std::string&&) = delete;  // the bytes must outlive the write
  ~GivenPayload() { detail::given_payload = previous_; }
  GivenPayload(const GivenPayload&) = delete;
  GivenPayload& operator=(const GivenPayload&) = delete;

 private:
  const std::string* previous_;
};

/// A generated type as every reader and writer here registers it (and, over
/// DynamicPubSubType, the dynamic reader of `updraft echo`):
/// - a payload its code cannot read (another encapsulation, such as XCDR2's, on which Fast
///   CDR 1 throws, a parameter list, or a short one) is refused and logged (the 1st, 10th,
///   100th ... of each type), never thrown into Fast DDS's threads;
/// - the payload's own bytes are kept for a reader that asks (detail::kept_payload), and
///   written as given for a writer that gives them (GivenPayload).
template <class PubSub>
class GeneratedType : public PubSub {
 public:
  using PubSub::PubSub;
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const std::string* bytes = detail::given_payload;
    if (!bytes) return PubSub::serialize(data, payload);
    detail::given_payload = nullptr;  // taken: for this write only
    if (bytes->size() < 4 || bytes->size() > payload->max_size) return false;
    std::copy(bytes->begin(), bytes->end(), reinterpret_cast<char*>(payload->data));
    payload->length = static_cast<std::uint32_t>(bytes->size());
    // The encapsulation's second byte: its lowest bit is the byte order (CDR_LE = 1).
    payload->encapsulation = ((*bytes)[1] & 1) ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (const char* why = detail::not_plain_cdr(payload->data, payload->length)) {
      detail::log_unreadable_payload(this->getName(), payload->data, payload->length, why);
      return false;
    }
    if (std::string* keep = detail::kept_payload) keep->assign(reinterpret_cast<const char*>(payload->data), payload->length);
    try {
      if (PubSub::deserialize(payload, data)) return true;
      detail::log_unreadable_payload(this->getName(), payload->data, payload->length, "shorter than its fields");
    } catch (const std::exception& e) {
      detail::log_unreadable_payload(this->getName(), payload->data, payload->length, e.what());
    }
    return false;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    if (const std::string* bytes = detail::given_payload) {
      const auto n = static_cast<std::uint32_t>(bytes->size());
      return [n] { return n; };
    }
    return PubSub::getSerializedSizeProvider(data);
  }
};

/// A generated type given a bound (Participant::bound_type): Fast DDS sizes each of its
/// payloads at the bound, so that it can share them in memory with readers on this host.
template <class PubSub>
class BoundedType : public GeneratedType<PubSub> {
 public:
  explicit BoundedType(std::uint32_t max_bytes) { this->m_typeSize = max_bytes; }
  bool is_bounded() const override { return true; }
};

/// The type a reader or writer of topic `topic_name` registers: bounded if the participant
/// was told a bound for it, else as generated (unbounded sequences and strings).
template <class T>
eprosima::fastdds::dds::TopicDataType* new_type(const Participant& participant, const std::string& topic_name) {
  if (const auto bound = participant.type_bound(topic_name)) return new BoundedType<typename Topic<T>::PubSubType>(*bound);
  return new GeneratedType<typename Topic<T>::PubSubType>();
}

/// What a sample takes on the wire: its CDR body and the 4-byte encapsulation header.
template <class T>
std::size_t serialized_bytes(const T& sample) {
  return T::getCdrSerializedSize(sample) + 4;
}

template <class T>
class Writer : public eprosima::fastdds::dds::DataWriterListener {
 public:
  /// `receiver`: the one process (instance) whose reader's match is latched
  /// (ever_matched_receiver: a routed writer's receiver); other writers latch none, so that
  /// nothing grows with the processes a long-lived writer meets.
  explicit Writer(Participant& participant, const std::vector<std::string>& partitions = {},
                  const char* profile = Topic<T>::kProfile, const std::optional<TopicNaming>& naming = std::nullopt,
                  std::optional<std::string> receiver = std::nullopt)
      : participant_(participant), receiver_(std::move(receiver)) {
    using namespace eprosima::fastdds::dds;
    const std::string topic_name = naming ? naming->topic : std::string(Topic<T>::kName);
    bound_ = participant.type_bound(topic_name);
    auto* type = new_type<T>(participant, topic_name);
    if (naming && !naming->type.empty()) type->setName(naming->type.c_str());
    auto* topic = participant.topic(topic_name, type);
    PublisherQos pqos = PUBLISHER_QOS_DEFAULT;
    for (const auto& p : partitions) pqos.partition().push_back(p.c_str());
    publisher_ = participant.get()->create_publisher(pqos);
    if (!publisher_) throw std::runtime_error(fmt::format("cannot create a publisher for {}", Topic<T>::kName));
    writer_ = publisher_->create_datawriter_with_profile(topic, profile, this, StatusMask::publication_matched());
    if (!writer_) {
      participant.get()->delete_publisher(publisher_);
      throw std::runtime_error(fmt::format("cannot create a writer for {} with QoS profile '{}'", Topic<T>::kName, profile));
    }
  }

  ~Writer() override {
    check_deleted(publisher_->delete_datawriter(writer_), "writer", Topic<T>::kName);
    check_deleted(participant_.get()->delete_publisher(publisher_), "publisher", Topic<T>::kName);
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// False when the sample could not be written (readers lagged past max_blocking_time).
  /// Throws std::length_error for a sample over its type's bound (Participant::bound_type).
  bool write(const T& sample) {
    check_bound(sample);
    return writer_->write(const_cast<T*>(&sample));
  }
  /// The same, stamped with `source_time` rather than now: what every reader finds in
  /// SampleInfo::source_timestamp (a detection carries its input's, see detections.idl).
  bool write(const T& sample, const eprosima::fastrtps::Time_t& source_time) {
    check_bound(sample);
    return writer_->write_w_timestamp(const_cast<T*>(&sample), eprosima::fastdds::dds::HANDLE_NIL, source_time) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  /// Waits until every matched reliable reader has acknowledged what was written, or the
  /// timeout passes (before a process exits, so its last samples are not lost with it).
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    const eprosima::fastrtps::Duration_t d(static_cast<std::int32_t>(ns / 1000000000),
                                           static_cast<std::uint32_t>(ns % 1000000000));
    return writer_->wait_for_acknowledgments(d) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  /// Asserts this writer's liveliness (for MANUAL_BY_TOPIC profiles). Fast DDS sends a
  /// heartbeat to every matched reader at each call.
  void assert_liveliness() { writer_->assert_liveliness(); }
  /// How often asserting liveliness is worth it: the profile's announcement period, and no
  /// more than a quarter of its lease (an infinite period or lease counts as an hour).
  std::chrono::nanoseconds liveliness_period() const {
    const auto& l = writer_->get_qos().liveliness();
    const auto ns = [](const eprosima::fastrtps::Duration_t& d) {
      if (d == eprosima::fastrtps::c_TimeInfinite) return std::chrono::nanoseconds(std::chrono::hours(1));
      return std::chrono::nanoseconds(std::chrono::seconds(d.seconds) + std::chrono::nanoseconds(d.nanosec));
    };
    return std::min(ns(l.announcement_period), ns(l.lease_duration) / 4);
  }

  /// Waits until at least `count` readers are matched, or the timeout passes.
  bool wait_for_readers(int count, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return matched_cv_.wait_for(lock, timeout, [&] { return matched_ >= count; });
  }
  int matched() const {
    std::lock_guard lock(mutex_);
    return matched_;
  }
  /// Whether a reader of the process `instance` (its participant's GUID prefix) is matched;
  /// other readers, a wildcard-partition `updraft echo` or recorder among them, do not count.
  bool matched_with(const std::string& instance) const {
    std::lock_guard lock(mutex_);
    return matched_with_.count(instance) > 0;
  }
  /// Whether a reader of the receiver given at construction was ever matched (latched as it
  /// matched: a reader that matched and went between two looks still counts); false without
  /// a receiver.
  bool ever_matched_receiver() const {
    std::lock_guard lock(mutex_);
    return ever_matched_receiver_;
  }

  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& info) override {
    {
      std::lock_guard lock(mutex_);
      matched_ = info.current_count;
      const std::string reader = instance_of_handle(info.last_subscription_handle);
      if (info.current_count_change > 0) {
        matched_with_.insert(reader);
        if (receiver_ && reader == *receiver_) ever_matched_receiver_ = true;
      } else if (info.current_count_change < 0) {
        if (const auto it = matched_with_.find(reader); it != matched_with_.end()) matched_with_.erase(it);
      }
      if (info.current_count == 0) matched_with_.clear();  // however the handles came, none is matched
    }
    matched_cv_.notify_all();
  }

 private:
  void check_bound(const T& sample) const {
    if (!bound_) return;
    const std::size_t bytes = serialized_bytes(sample);
    if (bytes > *bound_) {
      throw std::length_error(fmt::format("a {} sample of {} bytes is over its type's bound of {} bytes (under "
                                          "data-sharing, --data-sharing-runs caps the runs of an order)",
                                          Topic<T>::kName, bytes, *bound_));
    }
  }

  Participant& participant_;
  std::optional<std::uint32_t> bound_;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  mutable std::mutex mutex_;
  std::condition_variable matched_cv_;
  int matched_ = 0;
  std::multiset<std::string> matched_with_;  ///< the process instance of each matched reader
  const std::optional<std::string> receiver_;
  bool ever_matched_receiver_ = false;
};

template <class T>
class Reader : public eprosima::fastdds::dds::DataReaderListener {
 public:
  /// Called in the listener thread for each valid sample; the sample is the callback's to
  /// move from (a bulk sample's arrays can be taken over rather than copied).
  using OnSample = std::function<void(T&, const eprosima::fastdds::dds::SampleInfo&)>;
  using OnLiveliness = std::function<void(const eprosima::fastdds::dds::LivelinessChangedStatus&)>;

  /// With `wire_bytes`, each sample's payload as it came off the wire (encapsulation header
  /// and body, in its writer's byte order and layout) is in *wire_bytes when on_sample runs.
  Reader(Participant& participant, OnSample on_sample, const std::vector<std::string>& partitions = {},
         OnLiveliness on_liveliness = {}, const char* profile = Topic<T>::kProfile,
         const std::optional<TopicNaming>& naming = std::nullopt, std::string* wire_bytes = nullptr)
      : participant_(participant),
        on_sample_(std::move(on_sample)),
        on_liveliness_(std::move(on_liveliness)),
        wire_bytes_(wire_bytes) {
    using namespace eprosima::fastdds::dds;
    const std::string topic_name = naming ? naming->topic : std::string(Topic<T>::kName);
    auto* type = new_type<T>(participant, topic_name);
    if (naming && !naming->type.empty()) type->setName(naming->type.c_str());
    auto* topic = participant.topic(topic_name, type);
    SubscriberQos sqos = SUBSCRIBER_QOS_DEFAULT;
    for (const auto& p : partitions) sqos.partition().push_back(p.c_str());
    subscriber_ = participant.get()->create_subscriber(sqos);
    if (!subscriber_) throw std::runtime_error(fmt::format("cannot create a subscriber for {}", Topic<T>::kName));
    StatusMask mask = StatusMask::data_available() << StatusMask::subscription_matched() << StatusMask::liveliness_changed();
    reader_ = subscriber_->create_datareader_with_profile(topic, profile, this, mask);
    if (!reader_) {
      participant.get()->delete_subscriber(subscriber_);
      throw std::runtime_error(fmt::format("cannot create a reader for {} with QoS profile '{}'", Topic<T>::kName, profile));
    }
  }

  ~Reader() override {
    // Deleting the reader first stops callbacks before the callback objects go.
    reader_->set_listener(nullptr);
    check_deleted(subscriber_->delete_datareader(reader_), "reader", Topic<T>::kName);
    check_deleted(participant_.get()->delete_subscriber(subscriber_), "subscriber", Topic<T>::kName);
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  bool wait_for_writers(int count, std::chrono::milliseconds timeout) {
    std::unique_lock lock(mutex_);
    return matched_cv_.wait_for(lock, timeout, [&] { return matched_ >= count; });
  }
  int matched() const {
    std::lock_guard lock(mutex_);
    return matched_;
  }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    eprosima::fastdds::dds::SampleInfo info;
    // Fast DDS deserializes in take, on this thread: the type keeps the payload there. A
    // sample whose payload was not kept (its topic registered by another type in this
    // participant) is not handed on with the bytes of another.
    const std::string* given = std::exchange(detail::given_payload, nullptr);  // (a write that delivers here)
    const auto take = [&] {
      if (wire_bytes_) wire_bytes_->clear();
      detail::kept_payload = wire_bytes_;
      const bool taken = reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK;
      detail::kept_payload = nullptr;
      return taken;
    };
    while (take()) {
      if (!info.valid_data || !on_sample_) continue;
      if (wire_bytes_ && wire_bytes_->empty()) continue;
      on_sample_(sample_, info);
    }
    detail::given_payload = given;
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override {
    {
      std::lock_guard lock(mutex_);
      matched_ = info.current_count;
    }
    matched_cv_.notify_all();
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
    if (on_liveliness_) on_liveliness_(status);
  }

 private:
  using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
  Participant& participant_;
  OnSample on_sample_;
  OnLiveliness on_liveliness_;
  std::string* wire_bytes_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  T sample_;  // reused between takes; only the listener thread touches it
  mutable std::mutex mutex_;
  std::condition_variable matched_cv_;
  int matched_ = 0;
};

/// Why a sample is refused at the wire; nullopt = it may be used.
using Refusal = std::optional<std::string>;

/// The one gate for samples from the wire: a refused sample is counted and the first one
/// from each writer is logged (a writer that sends garbage at a high rate logs once).
class DropLog {
 public:
  DropLog() = default;
  /// True when `why` is empty. Otherwise counts the drop and, the first time for this
  /// writer, logs "dropped <what> from writer <guid>: <why>".
  bool admit(const Refusal& why, const eprosima::fastdds::dds::SampleInfo& info, const char* what);
  /// The same for a sample already taken, known by its writer's id (writer_id(info)).
  bool admit(const Refusal& why, const std::string& writer, const char* what);
  std::uint64_t total() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::uint64_t> per_writer_;
  std::uint64_t total_ = 0;
};

/// Writers of one routed topic into the partitions of its receivers, one per receiving
/// instance, made on first use. A writer is TRANSIENT_LOCAL (routed profiles), so a sample
/// written before its reader matched still arrives; it is freed once its reader is gone, so
/// no history addressed to one instance outlives it.
template <class T>
class RoutedWriter {
 public:
  /// `role`: the receivers' role, the partition prefix ("worker" -> "worker.<instance>").
  RoutedWriter(Participant& participant, const char* role) : participant_(participant), role_(role) {}

  /// False when the sample could not be written.
  bool write(const std::string& instance, const T& sample) {
    auto& slot = writers_[instance];
    if (!slot.writer) {
      slot.writer = std::make_unique<Writer<T>>(participant_, std::vector{partition_of(role_, instance)}, Topic<T>::kProfile,
                                                std::nullopt, instance);
      slot.created = std::chrono::steady_clock::now();
    }
    return slot.writer->write(sample);
  }

  /// Frees the writers whose receiver's reader has gone (matched once, now not), and those
  /// whose receiver never matched within `unmatched_for`. Only the receiver's own readers
  /// count: a reader of every partition (`updraft echo`, `updraft record` asked for a routed
  /// topic) matches each of these writers too, and kept them all, one per farm, worker or glider
  /// ever served (a worker under `updraft echo run_results` grew 117 kB a sweep). Returns
  /// how many were freed.
  std::size_t release_unmatched(std::chrono::milliseconds unmatched_for = std::chrono::seconds(60)) {
    std::size_t freed = 0;
    const auto now = std::chrono::steady_clock::now();
    for (auto it = writers_.begin(); it != writers_.end();) {
      Slot& s = it->second;
      const bool matched = s.writer->matched_with(it->first);
      s.ever_matched = s.ever_matched || matched || s.writer->ever_matched_receiver();
      if (!matched && (s.ever_matched || now - s.created > unmatched_for)) {
        it = writers_.erase(it);
        ++freed;
      } else {
        ++it;
      }
    }
    return freed;
  }
  void release(const std::string& instance) { writers_.erase(instance); }
  std::size_t size() const { return writers_.size(); }

 private:
  struct Slot {
    std::unique_ptr<Writer<T>> writer;
    std::chrono::steady_clock::time_point created;
    bool ever_matched = false;
  };
  Participant& participant_;
  const char* role_;
  std::map<std::string, Slot> writers_;
};

}  // namespace updraft::dds
