#include "dds/data_sharing.h"

#include <filesystem>
#include <fstream>
#include <system_error>

namespace updraft::dds {

namespace fs = std::filesystem;

namespace {

constexpr const char* kSegmentPrefix = "fast_datasharing_";

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::optional<std::uint16_t> data_sharing_segment_pid16(const std::string& name) {
  const std::string prefix = kSegmentPrefix;
  if (name.compare(0, prefix.size(), prefix) != 0) return std::nullopt;
  // 12 octets "hh." ... "hh", then '_'.
  const std::size_t from = prefix.size();
  constexpr std::size_t kOctets = 12;
  if (name.size() < from + kOctets * 3) return std::nullopt;
  std::uint8_t octet[kOctets];
  for (std::size_t i = 0; i < kOctets; ++i) {
    const std::size_t at = from + 3 * i;
    const int hi = hex_digit(name[at]);
    const int lo = hex_digit(name[at + 1]);
    const char sep = name[at + 2];
    if (hi < 0 || lo < 0 || sep != (i + 1 < kOctets ? '.' : '_')) return std::nullopt;
    octet[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return static_cast<std::uint16_t>(octet[4] | (octet[5] << 8));
}

std::set<std::string> mapped_files(const std::string& dir) {
  std::set<std::string> mapped;
  const std::string root = fs::path(dir).lexically_normal().string() + "/";
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/proc", ec)) {
    const std::string pid = entry.path().filename().string();
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream maps(entry.path() / "maps");  // gone or not ours to read: nothing from it
    std::string line;
    while (std::getline(maps, line)) {
      const auto at = line.find(root);
      if (at == std::string::npos) continue;
      std::string file = line.substr(at + root.size());
      if (const auto deleted = file.find(" (deleted)"); deleted != std::string::npos) file.erase(deleted);
      mapped.insert(file);
    }
  }
  return mapped;
}

std::vector<std::string> data_sharing_segments_of(int pid, const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (const auto p = data_sharing_segment_pid16(name); p && *p == static_cast<std::uint16_t>(pid & 0xffff)) {
      names.push_back(name);
    }
  }
  return names;
}

std::vector<std::string> remove_stale_data_sharing_segments(int pid, const std::string& dir) {
  std::vector<std::string> removed;
  std::error_code ec;
  const auto candidates = data_sharing_segments_of(pid, dir);
  if (candidates.empty()) return removed;
  const auto in_use = mapped_files(dir);
  for (const auto& name : candidates) {
    if (in_use.count(name) > 0) continue;
    if (fs::remove(fs::path(dir) / name, ec)) removed.push_back(name);
  }
  return removed;
}

}  // namespace updraft::dds
