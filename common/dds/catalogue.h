#pragma once
/// Every topic of updraft as tools that carry samples without looking into them see it (echo,
/// the recorder, the player, the Foxglove bridge): its short name, DDS name, IDL type and
/// file, QoS profile, partitions; and a reader and writer of its serialized samples (CDR,
/// XCDR1, with the 4-byte encapsulation header: the bytes on the wire, which MCAP's "cdr"
/// encoding and Foxglove's decoder expect). Both carry those bytes as they are, in their
/// first writer's byte order and layout: what is recorded, bridged or played is what was
/// received, not this library's encoding of it.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "dds/participant.h"
#include "dds/pubsub.h"
#include "dds/topics.h"

namespace updraft::dds {

struct CatalogueTopic {
  std::string name;      ///< what commands call it: "detections"
  std::string topic;     ///< the DDS topic: "updraft/detections"
  std::string type;      ///< the IDL type: "updraft::msg::ThermalDetection"
  std::string idl_stem;  ///< the IDL file it is defined in: "detections"
  const char* profile;
  std::vector<std::string> partitions;  ///< what a reader reads ("*" for routed topics)
  /// Routed to one instance's partition (the sweep's orders, air, flight states, results):
  /// their samples mean nothing outside the sweep that routed them, so recorder, player
  /// and bridge leave them to `updraft echo`.
  bool routed = false;
};

/// Every topic, in a fixed order.
const std::vector<CatalogueTopic>& catalogue();
/// The topic called `name` (short name or DDS name); throws InputError listing the known ones.
const CatalogueTopic& catalogue_topic(const std::string& name);
/// The short names, sorted, comma-separated, for help texts.
std::string catalogue_names(bool include_routed = true);

/// One serialized sample as it came off the wire.
struct RawSample {
  std::string cdr;                   ///< encapsulation header and payload, byte for byte as received
  std::uint64_t source_time_ns = 0;  ///< its writer's stamp (SampleInfo::source_timestamp)
  std::string writer;                ///< its writer's GUID
};

/// Reads one catalogue topic and hands over each valid sample serialized (on a DDS listener
/// thread: keep on_sample short).
class RawReader {
 public:
  using OnSample = std::function<void(const RawSample&)>;
  RawReader(Participant& participant, const CatalogueTopic& topic, OnSample on_sample);
  ~RawReader();
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;
  int matched() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// Writes serialized samples of one catalogue topic: each is decoded into its type first,
/// so what cannot be a sample of it is refused, never sent; what is sent is the bytes given.
class RawWriter {
 public:
  RawWriter(Participant& participant, const CatalogueTopic& topic);
  ~RawWriter();
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;
  /// False when `cdr` is not a sample of the topic's type, or the write failed.
  bool write(const std::string& cdr, std::uint64_t source_time_ns);
  int matched() const;
  bool wait_for_readers(int count, std::chrono::milliseconds timeout);
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// A serialized sample decoded into its type (for derived views of known topics); false
/// when the bytes are not one.
template <class T>
bool decode_cdr(const std::string& cdr, T& sample) {
  if (detail::not_plain_cdr(reinterpret_cast<const unsigned char*>(cdr.data()), static_cast<std::uint32_t>(cdr.size())))
    return false;
  typename Topic<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(cdr.size()));
  std::copy(cdr.begin(), cdr.end(), payload.data);
  payload.length = static_cast<std::uint32_t>(cdr.size());
  try {
    return type.deserialize(&payload, &sample);
  } catch (const std::exception&) {
    return false;  // Fast CDR throws NotEnoughMemoryException on short input
  }
}

/// A sample serialized as its writer would put it on the wire.
template <class T>
std::string encode_cdr(const T& sample) {
  typename Topic<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(const_cast<T*>(&sample))());
  type.serialize(const_cast<T*>(&sample), &payload);
  return std::string(reinterpret_cast<const char*>(payload.data), payload.length);
}

}  // namespace updraft::dds
