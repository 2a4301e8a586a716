#include "dds/pubsub.h"

namespace updraft::dds {

bool DropLog::drop(const std::string& writer) {
  std::lock_guard lock(mutex_);
  ++total_;
  return ++per_writer_[writer] == 1;
}

std::uint64_t DropLog::total() const {
  std::lock_guard lock(mutex_);
  return total_;
}

}  // namespace updraft::dds
