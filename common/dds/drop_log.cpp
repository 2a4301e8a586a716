#include <spdlog/spdlog.h>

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

}  // namespace updraft::dds
