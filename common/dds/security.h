#pragma once
/// DDS-Security for updraft: the PKI (`updraft pki`), the files each process reads, the
/// checks run before Fast DDS sees them, and the participant properties that turn on
/// authentication (PKI-DH), access control (Access-Permissions) and encryption
/// (AES-GCM-GMAC).
///
/// A PKI folder, as `pki_init` writes it:
///   ca/identity_ca.key, ca/permissions_ca.key   the CAs' keys: keep them off the hosts
///   identity_ca.pem, permissions_ca.pem         the two CAs (separate: Fast DDS 2.9.1
///                                               predates the chain-of-trust fix of
///                                               CVE-2023-24010)
///   governance.xml, governance.p7s              the domain's rules, and signed (S/MIME)
///   hosts/<host>/<role>/cert.pem, key.pem,      one identity per role and host, and its
///     permissions.xml, permissions.p7s          permissions, signed
/// A host needs its own hosts/<host>/ and the top-level public files, never ca/.

#include <chrono>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace updraft::dds {

/// The roles of a secure deployment. Each may write only its own topics: the farm orders
/// and progress; the atmosphere air; the glider flight states; the worker run results;
/// the detector detections and thermal estimates; the subscriber nothing (it reads
/// detections, thermal estimates and progress).
const std::vector<std::string>& secure_roles();

/// The topics (and partitions) a role may publish and subscribe, as its permissions say.
struct TopicGrant {
  std::string topic;
  std::string partition;  ///< "" for the default partition
};
struct RoleGrants {
  std::vector<TopicGrant> publish;
  std::vector<TopicGrant> subscribe;
};
/// Throws InputError for an unknown role.
RoleGrants grants_of(const std::string& role);

struct PkiOptions {
  std::vector<std::string> hosts;  ///< default: this machine's name
  int days = 365;                  ///< validity of every certificate and permission
  int backdate_days = 0;           ///< validity starts this many days ago
  std::string organization = "updraft";
  /// What the permissions grant; the role's own when unset (a narrower grant for a tool, or
  /// the grants of an older release).
  std::optional<RoleGrants> grants;
};

/// Creates a PKI folder (see above) for every role on every host. Throws InputError if
/// `dir` already holds one, or for a bad host name.
void pki_init(const std::string& dir, const PkiOptions& options);

/// Issues (or re-issues) one identity and its permissions with the folder's CAs: a new
/// host, a renewal, or (with days and backdate_days) one that has already expired.
void pki_issue(const std::string& dir, const std::string& role, const std::string& host, const PkiOptions& options);

/// What one process reads.
struct SecurityFiles {
  std::string identity_ca;
  std::string identity_certificate;
  std::string private_key;
  std::string permissions_ca;
  std::string governance;
  std::string permissions;
};

/// The files of `role` on `host` in the PKI folder `dir` (`host` "": this machine's).
SecurityFiles security_files(const std::string& dir, const std::string& role, const std::string& host = "");

/// What Fast DDS checks too, with the file and the reason in one line (it says only
/// "Cannot create participant due to initialization error"): every file is there and
/// parses; the certificate is signed by the identity CA and valid at `now`; the key is the
/// certificate's; governance and permissions are S/MIME signed by the permissions CA;
/// the permissions grant the certificate's subject and are valid at `now`. Throws InputError.
void check_security_files(const SecurityFiles& files,
                          std::chrono::system_clock::time_point now = std::chrono::system_clock::now());

/// The files of `role` when `dir` is given, else nullopt (plain DDS).
std::optional<SecurityFiles> security_for(const std::string& dir, const std::string& role, const std::string& host = "");

/// Participant properties for the three builtin plugins with these files.
std::vector<std::pair<std::string, std::string>> security_properties(const SecurityFiles& files);

/// The subject a role's certificate on a host carries, as permissions name it.
std::string subject_of(const std::string& role, const std::string& host, const std::string& organization = "updraft");

}  // namespace updraft::dds
