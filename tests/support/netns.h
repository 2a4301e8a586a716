#pragma once
/// Several hosts on one machine for the multi-host tests: Linux network namespaces joined by
/// a bridge that lives in a namespace of its own, so nothing touches the machine's own
/// network and every address is one the test made. Needs root and iproute2; everything is
/// removed on destruction (processes left inside are killed first).

#include <string>
#include <vector>

namespace updraft::test {

class NetnsCluster {
 public:
  /// `hosts` namespaces "<prefix>-h<i>" with eth0 at 10.<subnet>.0.<i+1>/24 on a bridge in
  /// "<prefix>-sw". With `multicast` false the interfaces refuse multicast and there is no
  /// multicast route, so only unicast discovery can work.
  NetnsCluster(std::string prefix, int hosts, int subnet, bool multicast);
  ~NetnsCluster();
  NetnsCluster(const NetnsCluster&) = delete;
  NetnsCluster& operator=(const NetnsCluster&) = delete;

  std::string ns(int host) const;
  std::string ip(int host) const;
  /// argv run inside host `host`'s namespace.
  std::vector<std::string> in(int host, std::vector<std::string> argv) const;
  /// Cuts (or restores) host `host`'s link to the bridge.
  void link(int host, bool up) const;

  /// Whether this machine can make namespaces (root, `ip netns`); `why` says what is missing.
  static bool available(std::string* why);

 private:
  void run(const std::vector<std::string>& argv) const;
  std::string prefix_;
  int hosts_;
  int subnet_;
};

}  // namespace updraft::test
