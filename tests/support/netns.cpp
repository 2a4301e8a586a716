#include "support/netns.h"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <stdexcept>

#include "util/subprocess.h"

namespace updraft::test {
namespace {

const char* kIp = "/usr/sbin/ip";

}  // namespace

bool NetnsCluster::available(std::string* why) {
  if (geteuid() != 0) {
    if (why) *why = "needs root (network namespaces)";
    return false;
  }
  if (access(kIp, X_OK) != 0) {
    if (why) *why = "needs iproute2 (/usr/sbin/ip)";
    return false;
  }
  return true;
}

void NetnsCluster::run(const std::vector<std::string>& argv) const {
  std::string out, err;
  const int rc = updraft::run_command(argv, &out, &err, std::chrono::seconds(30));
  if (rc != 0) {
    std::string line;
    for (const auto& a : argv) line += a + " ";
    throw std::runtime_error(fmt::format("{}failed ({}): {}", line, rc, err));
  }
}

NetnsCluster::NetnsCluster(std::string prefix, int hosts, int subnet, bool multicast)
    : prefix_(std::move(prefix)), hosts_(hosts), subnet_(subnet) {
  const std::string sw = prefix_ + "-sw";
  run({kIp, "netns", "add", sw});
  run({kIp, "-n", sw, "link", "add", "br0", "type", "bridge"});
  run({kIp, "-n", sw, "link", "set", "br0", "up"});
  for (int h = 0; h < hosts_; ++h) {
    const std::string name = ns(h);
    const std::string port = fmt::format("p{}", h);
    run({kIp, "netns", "add", name});
    run({kIp, "-n", sw, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", name});
    run({kIp, "-n", sw, "link", "set", port, "master", "br0", "up"});
    run({kIp, "-n", name, "addr", "add", ip(h) + "/24", "dev", "eth0"});
    run({kIp, "-n", name, "link", "set", "lo", "up"});
    run({kIp, "-n", name, "link", "set", "eth0", "multicast", multicast ? "on" : "off"});
    run({kIp, "-n", name, "link", "set", "eth0", "up"});
    if (multicast) run({kIp, "-n", name, "route", "add", "224.0.0.0/4", "dev", "eth0"});
  }
}

NetnsCluster::~NetnsCluster() {
  std::vector<std::string> names{prefix_ + "-sw"};
  for (int h = 0; h < hosts_; ++h) names.push_back(ns(h));
  for (const auto& n : names) {
    std::string pids;
    updraft::run_command({kIp, "netns", "pids", n}, &pids, nullptr, std::chrono::seconds(10));
    std::size_t at = 0;
    while (at < pids.size()) {
      const auto end = pids.find('\n', at);
      const std::string pid = pids.substr(at, end == std::string::npos ? std::string::npos : end - at);
      if (!pid.empty()) kill(std::stoi(pid), SIGKILL);
      if (end == std::string::npos) break;
      at = end + 1;
    }
    updraft::run_command({kIp, "netns", "del", n}, nullptr, nullptr, std::chrono::seconds(10));
  }
}

std::string NetnsCluster::ns(int host) const { return fmt::format("{}-h{}", prefix_, host); }

std::string NetnsCluster::ip(int host) const { return fmt::format("10.{}.0.{}", subnet_, host + 1); }

std::vector<std::string> NetnsCluster::in(int host, std::vector<std::string> argv) const {
  std::vector<std::string> out{kIp, "netns", "exec", ns(host)};
  out.insert(out.end(), argv.begin(), argv.end());
  return out;
}

void NetnsCluster::link(int host, bool up) const {
  run({kIp, "-n", prefix_ + "-sw", "link", "set", fmt::format("p{}", host), up ? "up" : "down"});
}

}  // namespace updraft::test
