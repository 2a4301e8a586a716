#include "util/shm.h"

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

namespace updraft {
namespace fs = std::filesystem;

std::size_t remove_unused_fastdds_shm_files(const std::string& dir) {
  std::set<std::string> candidates;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("fastrtps_", 0) == 0 || name.rfind("sem.fastrtps_", 0) == 0) candidates.insert(e.path().string());
  }
  if (candidates.empty()) return 0;
  // Every file some process has mapped (segments, ports and named semaphores all are).
  std::set<std::string> in_use;
  for (const auto& proc : fs::directory_iterator("/proc", ec)) {
    const std::string pid = proc.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream maps(proc.path() / "maps");
    for (std::string line; std::getline(maps, line);) {
      const auto pos = line.find(dir + "/");
      if (pos == std::string::npos) continue;
      std::string path = line.substr(pos);
      if (const auto del = path.find(" (deleted)"); del != std::string::npos) path.resize(del);
      in_use.insert(path);
    }
    // Files held open without a mapping (lock files) count as in use too.
    for (const auto& fd : fs::directory_iterator(proc.path() / "fd", ec)) {
      std::error_code link_ec;
      const auto target = fs::read_symlink(fd.path(), link_ec);
      if (!link_ec) in_use.insert(target.string());
    }
  }
  std::size_t removed = 0;
  for (const auto& f : candidates) {
    if (in_use.count(f)) continue;
    if (fs::remove(f, ec)) ++removed;
  }
  return removed;
}

}  // namespace updraft
