#include "command.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <stdexcept>

namespace updraft::cli {
namespace {

std::vector<Command>& registry() {
  static std::vector<Command> all;  // built before main, read after: no lock needed
  return all;
}

}  // namespace

bool register_command(Command command) {
  auto& all = registry();
  if (std::any_of(all.begin(), all.end(), [&](const Command& c) { return c.name == command.name; }))
    throw std::logic_error("updraft: the command '" + command.name + "' is registered twice");
  all.push_back(std::move(command));
  return true;
}

std::vector<Command> commands() {
  auto all = registry();
  std::stable_sort(all.begin(), all.end(), [](const Command& a, const Command& b) { return a.order < b.order; });
  return all;
}

void add_dds_options(CLI::App& command, std::optional<int>& domain, std::string& qos) {
  command.add_option("--domain", domain, "DDS domain id (default: $UPDRAFT_DOMAIN_ID, else 0)");
  command.add_option("--qos", qos, "Fast DDS XML profiles (default: deploy/dds/profiles.xml)");
}

}  // namespace updraft::cli
