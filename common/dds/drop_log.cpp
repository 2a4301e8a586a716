#include <spdlog/spdlog.h>

#include <map>
#include <mutex>

#include "dds/pubsub.h"

namespace updraft::dds {

bool DropLog::admit(const Refusal& why, const eprosima::fastdds::dds::SampleInfo& info, const char* what) {
  return why ? admit(why, writer_id(info), what) : true;
}

bool DropLog::admit(const Refusal& why, const std::string& writer, const char* what) {
  if (!why) return true;
  bool first = false;
  {
    std::lock_guard lock(mutex_);
    ++total_;
    first = ++per_writer_[writer] == 1;
  }
  if (first) spdlog::warn("dropped {} from writer {}: {}", what, writer, *why);
  return false;
}

std::uint64_t DropLog::total() const {
  std::lock_guard lock(mutex_);
  return total_;
}

}  // namespace updraft::dds

namespace updraft::dds {

void check_deleted(const eprosima::fastrtps::types::ReturnCode_t& rc, const char* what, const char* topic) {
  if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
    spdlog::warn("the {} of {} could not be deleted (Fast DDS return code {})", what, topic, rc());
}

namespace detail {

void log_unreadable_payload(const std::string& type, const unsigned char* data, std::uint32_t length, const char* why) {
  static std::mutex mutex;
  static std::map<std::string, std::uint64_t> refused;
  std::uint64_t n = 0;
  {
    std::lock_guard lock(mutex);
    n = ++refused[type];
  }
  // The 1st, 10th, 100th ... of a type: a writer that sends them at a high rate logs a few lines.
  std::uint64_t m = n;
  while (m % 10 == 0) m /= 10;
  if (m != 1) return;
  const std::string encapsulation = length >= 2 ? fmt::format("0x{:02x}{:02x}", data[0], data[1]) : "none";
  spdlog::warn("refused a {} payload of {} bytes that its generated code cannot read (encapsulation {}: {}); {} of this "
               "type refused so far",
               type, length, encapsulation, why, n);
}

}  // namespace detail

}  // namespace updraft::dds
