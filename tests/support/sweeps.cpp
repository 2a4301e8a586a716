#include "support/sweeps.h"

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "support/sweep_logs.h"

namespace updraft::test {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string in_process_results(const std::string& experiment, const std::string& dir) {
  if (!fs::is_regular_file(dir + "/results.pb")) {
    std::string err;
    const int rc = run_command({UPDRAFT_BIN_DIR "/updraft", "sweep", "--in-process", experiment, "--out", dir, "--no-plots"},
                               nullptr, &err, 300s);
    EXPECT_EQ(rc, 0) << "the in-process reference of " << experiment << " failed:\n" << err;
    if (rc != 0) return "";
  }
  return read_file(dir + "/results.pb");
}

std::string cmdline_of(int pid) {
  std::string s = read_file("/proc/" + std::to_string(pid) + "/cmdline");
  std::replace(s.begin(), s.end(), '\0', ' ');
  return s;
}

std::vector<int> children_of(int parent, const std::string& needle) {
  std::vector<int> out;
  for (const auto& proc : fs::directory_iterator("/proc")) {
    const std::string pid = proc.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = read_file(proc.path() / "stat");
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    char state = 0;
    int ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent && state != 'Z' && cmdline_of(std::stoi(pid)).find(needle) != std::string::npos) {
      out.push_back(std::stoi(pid));
    }
  }
  return out;
}

std::set<std::string> shm_files() {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator("/dev/shm")) {
    // The shared-memory transport's ports and data-sharing's segments.
    const std::string name = e.path().filename().string();
    if (name.find("fastrtps") != std::string::npos || name.find("fast_datasharing") != std::string::npos) out.insert(name);
  }
  return out;
}

::testing::AssertionResult swept_like_in_process(const std::string& out_dir, const std::string& reference,
                                                 int min_workers, int max_workers) {
  const std::string got = read_file(out_dir + "/results.pb");
  if (got.empty()) return ::testing::AssertionFailure() << out_dir << "/results.pb is missing or empty";
  if (reference.empty()) return ::testing::AssertionFailure() << "no in-process reference to compare with";
  if (got != reference)
    return ::testing::AssertionFailure() << out_dir << "/results.pb (" << got.size()
                                         << " bytes) differs from the in-process sweep's (" << reference.size() << " bytes)";
  const int n = contributors(out_dir);
  if (n < min_workers || n > max_workers)
    return ::testing::AssertionFailure() << n << " worker processes counted in " << out_dir << "/report.md, not "
                                         << min_workers << " ... " << max_workers << ":\n"
                                         << read_file(out_dir + "/report.md");
  return ::testing::AssertionSuccess() << "the in-process bytes, from " << n << " workers";
}

}  // namespace updraft::test
