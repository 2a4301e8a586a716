// libFuzzer: every topic's samples as a foreign writer could send them. The first byte
// picks the type; the rest is the serialized payload (encapsulation header, then CDR) as
// it comes off the wire. What deserializes goes through the same check() the services
// run before they use a sample (a plan of the quick preset for the sweep's types).
// Property: whatever deserializes serializes again, and that serialization deserializes to
// the same value: its own serialization again, byte for byte (bytes, not ==, so that a NaN
// compares equal to itself). A sample a reader accepts is one a writer could have sent.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dds/wire.h"
#include "pipeline/service.h"
#include "pipeline/wire.h"

namespace {

namespace wire = updraft::dds;
namespace pipeline = updraft::pipeline;

const updraft::experiment::SweepPlan& plan() {
  static const auto p = updraft::experiment::load_plan({UPDRAFT_SOURCE_DIR "/deploy/experiments/quick.textproto"});
  return p;
}

const std::string& sweep_id() {
  static const std::string id = pipeline::sweep_id_of(plan());
  return id;
}

const std::string kSender = "0123456789abcdef01234567";

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "wire_fuzz: round trip broken: %s\n", what);
  std::abort();
}

/// Deserializes `T` from `size` bytes; false when they do not deserialize.
template <class T>
bool deserialize(const std::uint8_t* data, std::size_t size, T& sample) {
  if (size == 0) return false;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  typename wire::Topic<T>::PubSubType type;
  try {
    return type.deserialize(&payload, &sample);
  } catch (...) {  // Fast CDR throws on a payload shorter than it says
    return false;
  }
}

/// The sample's serialization, as a writer of ours would send it.
template <class T>
std::vector<std::uint8_t> serialize(T& sample) {
  typename wire::Topic<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  try {
    if (!type.serialize(&sample, &payload)) broken("a deserialized sample does not serialize");
  } catch (...) {
    broken("serializing a deserialized sample throws");
  }
  return {payload.data, payload.data + payload.length};
}

/// Deserializes `T`, and checks the round trip of what did.
template <class T>
bool read(const std::uint8_t* data, std::size_t size, T& sample) {
  if (!deserialize(data, size, sample)) return false;
  const std::vector<std::uint8_t> once = serialize(sample);
  T again;
  if (!deserialize(once.data(), once.size(), again)) broken("a sample's own serialization does not deserialize");
  if (serialize(again) != once) broken("serialize(deserialize(serialize(x))) differs from serialize(x)");
  return true;
}

template <class T>
void sweep_sample(const std::uint8_t* data, std::size_t size) {
  T s;
  if (read(data, size, s)) (void)pipeline::check(s, plan(), sweep_id(), kSender);
}

template <class T>
void live_sample(const std::uint8_t* data, std::size_t size) {
  T s;
  if (read(data, size, s)) (void)wire::check(s);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t kind = data[0];
  ++data;
  --size;
  switch (kind % 11) {
    case 0: sweep_sample<updraft::sweep::WorkOrder>(data, size); break;
    case 1: sweep_sample<updraft::sweep::AirBatch>(data, size); break;
    case 2: {
      updraft::sweep::FlightStateBatch b;
      // A batch that passes its check must also convert to what a worker holds.
      if (read(data, size, b) && !pipeline::check(b, plan(), sweep_id(), kSender)) (void)pipeline::order_data_of(std::move(b));
      break;
    }
    case 3: sweep_sample<updraft::sweep::RunResults>(data, size); break;
    case 4: {
      updraft::sweep::ServiceStatus s;
      if (read(data, size, s)) (void)wire::check(s, kSender);
      break;
    }
    case 5: live_sample<updraft::msg::LiveFlightState>(data, size); break;
    case 6: live_sample<updraft::msg::ThermalDetection>(data, size); break;
    case 7: live_sample<updraft::msg::ThermalEstimate>(data, size); break;
    case 8: live_sample<updraft::msg::GliderPositionBatch>(data, size); break;
    case 9: live_sample<updraft::msg::LiveAirBatch>(data, size); break;
    case 10: live_sample<updraft::msg::LiveThermalField>(data, size); break;
  }
  return 0;
}
