// `updraft dds-profile --peers HOST,...`: a Fast DDS profiles file for unicast discovery.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <memory>

#include "command.h"
#include "dds/participant.h"
#include "dds/profile_gen.h"
#include "util/error.h"

namespace updraft::cli {
namespace {

struct ProfileOptions {
  dds::UnicastProfileOptions unicast;
  std::string base = dds::resolve_profiles_file("");
  std::string out;
};

CommandRun add_dds_profile(CLI::App& app) {
  auto options = std::make_shared<ProfileOptions>();
  auto* c = app.add_subcommand("dds-profile", "write a Fast DDS profiles file for unicast discovery of a host list");
  c->add_option("--peers", options->unicast.peers, "hosts (names or IPv4 addresses), comma-separated")
      ->required()
      ->delimiter(',');
  c->add_option("--participants-per-host", options->unicast.participants_per_host,
                "participant ids probed per host: more than the processes any host runs")
      ->capture_default_str();
  c->add_option("--base", options->base, "profiles file to start from")->capture_default_str()->check(CLI::ExistingFile);
  c->add_option("--out", options->out, "write here (default: standard output)");
  return [options] {
    const std::string xml = dds::unicast_profiles(options->base, options->unicast);
    if (options->out.empty()) {
      std::fputs(xml.c_str(), stdout);
    } else {
      std::ofstream out(options->out);
      if (!(out << xml)) throw InputError(options->out + ": cannot write");
    }
    return 0;
  };
}

[[maybe_unused]] const bool kDdsProfileRegistered = register_command({100, "dds-profile", add_dds_profile});

}  // namespace
}  // namespace updraft::cli
