#pragma once
/// Profiles for unicast discovery, where multicast is absent (most clusters): a copy of a
/// Fast DDS profiles file whose participant profile lists every host as an initial peer,
/// with enough participant ids probed per host for all the processes it runs (Fast DDS 2.9
/// probes 4 unless the transport's maxInitialPeersRange says more).

#include <string>
#include <vector>

namespace updraft::dds {

struct UnicastProfileOptions {
  std::vector<std::string> peers;  ///< host names or IPv4 addresses
  unsigned participants_per_host = 16;
};

/// The profiles XML (text) of `base_file` with the peers added. Host names are resolved
/// here (IPv4). Throws InputError naming the file, the peer or the missing element.
std::string unicast_profiles(const std::string& base_file, const UnicastProfileOptions& options);

}  // namespace updraft::dds
