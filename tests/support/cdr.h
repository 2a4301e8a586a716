#pragma once
// Samples as another writer may put them on the wire, for tests of what carries bytes on.

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fmt/format.h>

#include <string>
#include <vector>

namespace updraft::test {

/// `sample` serialized big-endian (encapsulation CDR_BE), as a big-endian host or another
/// vendor's writer may send it: what this library's writers, on a little-endian host, never
/// produce.
template <class T>
std::string big_endian_cdr(const T& sample) {
  std::vector<char> buffer(T::getCdrSerializedSize(sample) + 4);
  eprosima::fastcdr::FastBuffer fast(buffer.data(), buffer.size());
  eprosima::fastcdr::Cdr ser(fast, eprosima::fastcdr::Cdr::BIG_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
  ser.serialize_encapsulation();
  sample.serialize(ser);
  return std::string(buffer.data(), ser.getSerializedDataLength());
}

/// Bytes as lower-case hex, for failures that show where two payloads differ.
inline std::string hex(const std::string& bytes) {
  std::string out;
  for (unsigned char c : bytes) out += fmt::format("{:02x}", c);
  return out;
}

}  // namespace updraft::test
