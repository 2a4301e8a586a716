// `updraft pki init|issue|check`: certificates and signed permissions for DDS-Security.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <memory>

#include "command.h"
#include "dds/security.h"

namespace updraft::cli {
namespace {

struct PkiCli {
  dds::PkiOptions pki;
  std::string dir, role, host;
};

CommandRun add_pki(CLI::App& app) {
  auto o = std::make_shared<PkiCli>();
  auto* pki = app.add_subcommand("pki", "certificates and signed permissions for DDS-Security");
  pki->require_subcommand(1);
  auto* init = pki->add_subcommand("init", "make the identity CA, the permissions CA, governance, and an identity "
                                           "with permissions for every role on every host");
  init->add_option("folder", o->dir, "new PKI folder")->required();
  init->add_option("--hosts", o->pki.hosts, "host names (default: this machine's)")->delimiter(',');
  init->add_option("--days", o->pki.days, "validity of the identities and permissions")
      ->capture_default_str()
      ->check(CLI::Range(1, 36500));
  auto* issue = pki->add_subcommand("issue", "issue one more identity and its permissions with a folder's CAs");
  issue->add_option("folder", o->dir, "PKI folder")->required()->check(CLI::ExistingDirectory);
  issue->add_option("--role", o->role, "farm, atmosphere, glider, worker, detector or subscriber")->required();
  issue->add_option("--host", o->host, "host name (default: this machine's)");
  issue->add_option("--days", o->pki.days, "validity")->capture_default_str()->check(CLI::Range(1, 36500));
  issue->add_option("--backdate-days", o->pki.backdate_days, "validity starts this many days ago")->check(CLI::Range(0, 36500));
  auto* check = pki->add_subcommand("check", "check one role's files as a process would, before Fast DDS does");
  check->add_option("folder", o->dir, "PKI folder")->required()->check(CLI::ExistingDirectory);
  check->add_option("--role", o->role, "the role")->required();
  check->add_option("--host", o->host, "host name (default: this machine's)");
  return [o, init, issue] {
    if (*init) {
      dds::pki_init(o->dir, o->pki);
      spdlog::info("PKI in {}: keep {}/ca private; a host needs the top-level files and its own hosts/<host>/", o->dir, o->dir);
    } else if (*issue) {
      dds::pki_issue(o->dir, o->role, o->host, o->pki);
      spdlog::info("issued {} on {} in {}", o->role, o->host.empty() ? "this host" : o->host, o->dir);
    } else {
      const auto files = dds::security_files(o->dir, o->role, o->host);
      dds::check_security_files(files);
      std::printf("%s: good for role %s\n", files.identity_certificate.c_str(), o->role.c_str());
    }
    return 0;
  };
}

[[maybe_unused]] const bool kPkiRegistered = register_command({30, "pki", add_pki});

}  // namespace
}  // namespace updraft::cli
