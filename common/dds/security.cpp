#include "dds/security.h"

#include "dds/participant.h"

#include <fmt/format.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <tinyxml2.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include "util/error.h"
#include "util/subprocess.h"

namespace updraft::dds {
namespace fs = std::filesystem;

namespace {

template <class T, void (*Free)(T*)>
struct Deleter {
  void operator()(T* p) const { Free(p); }
};
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;

/// OpenSSL's last error as text ("" when none), clearing the queue.
std::string openssl_error() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    out += (out.empty() ? "" : "; ") + std::string(buf);
  }
  return out;
}

[[noreturn]] void fail(const std::string& what) {
  const std::string why = openssl_error();
  throw std::runtime_error(why.empty() ? what : what + ": " + why);
}

const char* const kIdentityCa = "identity_ca.pem";
/// Validity starts this long before now: hosts whose clocks are a little behind.
constexpr long kClockSlack_s = 3600;
const char* const kPermissionsCa = "permissions_ca.pem";
const char* const kGovernance = "governance.p7s";

void check_host_name(const std::string& host) {
  if (host.empty() || host.size() > 64 || host.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.-") != std::string::npos) {
    throw InputError(fmt::format("host name '{}': use 1 ... 64 letters, digits, '.' or '-'", host));
  }
}

const std::map<std::string, RoleGrants>& all_grants() {
  // Partitions: a routed topic is written into its receiver's partition ("worker.<instance>");
  // presence into the default one and its role's ("presence.worker": dds/presence.h).
  static const std::map<std::string, RoleGrants> grants = {
      {"farm",
       {{{"updraft/presence", ""}, {"updraft/presence", "presence.*"}, {"updraft/work_orders", "atmosphere.*"}, {"updraft/sweep_progress", ""}},
        {{"updraft/presence", ""}, {"updraft/presence", "presence.*"}, {"updraft/run_results", "farm.*"}}}},
      {"atmosphere",
       {{{"updraft/presence", ""}, {"updraft/presence", "presence.*"}, {"updraft/air_samples", "glider.*"}, {"updraft/live/air", "glider.*"},
         {"updraft/live/thermal_field", ""}},
        {{"updraft/presence", ""}, {"updraft/presence", "presence.*"}, {"updraft/work_orders", "atmosphere.*"}, {"updraft/live/positions", ""}}}},
      {"glider",
       {{{"updraft/presence", ""}, {"updraft/presence", "presence.*"}, {"updraft/flight_states", "worker.*"}, {"updraft/live/positions", ""},
         {"updraft/live/flight_states", ""}},
        {{"updraft/presence", ""}, {"updraft/presence", "presence.*"}, {"updraft/air_samples", "glider.*"}, {"updraft/live/air", "glider.*"}}}},
      {"worker",
       {{{"updraft/presence", ""}, {"updraft/presence", "presence.*"}, {"updraft/run_results", "farm.*"}},
        {{"updraft/presence", ""}, {"updraft/presence", "presence.*"}, {"updraft/flight_states", "worker.*"}}}},
      // The detector's topics under ROS 2's names too (--ros-naming: "rt/" before the name).
      {"detector",
       {{{"updraft/detections", ""}, {"updraft/thermals", ""}, {"rt/updraft/detections", ""}, {"rt/updraft/thermals", ""}},
        {{"updraft/live/flight_states", ""}}}},
      // Reads what a tool shows or scores (detections, estimates, progress, and the live
      // flight's truth for `updraft live` and the web view); writes nothing.
      {"subscriber",
       {{},
        {{"updraft/detections", ""}, {"updraft/thermals", ""}, {"rt/updraft/detections", ""}, {"rt/updraft/thermals", ""},
         {"updraft/sweep_progress", ""}, {"updraft/live/flight_states", ""}, {"updraft/live/thermal_field", ""},
         {"updraft/live/air", "glider.*"}}}},
  };
  return grants;
}

std::string iso_time(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

/// Parses the permissions' "YYYY-MM-DDTHH:MM:SS" (UTC); nullopt when malformed.
std::optional<std::time_t> parse_iso_time(const char* text) {
  std::tm tm{};
  if (!text || !strptime(text, "%Y-%m-%dT%H:%M:%S", &tm)) return std::nullopt;
  return timegm(&tm);
}

Key make_key() {
  Key key(EVP_EC_gen("P-256"));  // ECDSA-SHA256: what Fast DDS's builtin plugins accept
  if (!key) fail("cannot generate an EC key");
  return key;
}

void add_extension(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (!ext) fail(fmt::format("cannot make extension {}", value));
  X509_add_ext(cert, ext, -1);
  X509_EXTENSION_free(ext);
}

/// A certificate for `key` named (O, CN), signed by `issuer` (nullptr: self-signed), valid
/// from `backdate_days` ago for `days`.
Cert make_cert(const std::string& organization, const std::string& common_name, EVP_PKEY* key, X509* issuer,
               EVP_PKEY* issuer_key, int days, int backdate_days, bool ca) {
  Cert cert(X509_new());
  X509_set_version(cert.get(), 2);
  unsigned char serial[8];
  if (RAND_bytes(serial, sizeof serial) != 1) throw std::runtime_error("no random bytes for a certificate serial (RAND_bytes)");
  serial[0] &= 0x7f;
  BIGNUM* bn = BN_bin2bn(serial, sizeof serial, nullptr);
  BN_to_ASN1_INTEGER(bn, X509_get_serialNumber(cert.get()));
  BN_free(bn);
  // An hour's slack before now, for hosts whose clocks are a little behind.
  X509_gmtime_adj(X509_getm_notBefore(cert.get()), -static_cast<long>(backdate_days) * 86400L - kClockSlack_s);
  X509_gmtime_adj(X509_getm_notAfter(cert.get()), static_cast<long>(days - backdate_days) * 86400L);
  X509_set_pubkey(cert.get(), key);
  X509_NAME* name = X509_get_subject_name(cert.get());
  // DN order O, CN: its RFC 2253 form (what Fast DDS 2.9.1 compares, in order) is "CN=...,O=...".
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(organization.c_str()), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC, reinterpret_cast<const unsigned char*>(common_name.c_str()), -1, -1, 0);
  X509_set_issuer_name(cert.get(), issuer ? X509_get_subject_name(issuer) : name);
  X509* signer = issuer ? issuer : cert.get();
  add_extension(cert.get(), signer, NID_basic_constraints, ca ? "critical,CA:TRUE" : "critical,CA:FALSE");
  add_extension(cert.get(), signer, NID_subject_key_identifier, "hash");
  // No keyUsage on the CAs: a CA restricted to certificate signing cannot sign the
  // governance and permissions documents.
  if (!ca) add_extension(cert.get(), signer, NID_key_usage, "critical,digitalSignature,keyAgreement");
  if (X509_sign(cert.get(), issuer_key ? issuer_key : key, EVP_sha256()) == 0) fail("cannot sign a certificate");
  return cert;
}

/// Writes `bytes` to `path`, a secret (a private key) readable by its owner alone from the
/// moment the file exists: created with mode 0600, and set to it before a byte is written
/// where the file was there already.
void write_file(const fs::path& path, const std::string& bytes, bool secret = false) {
  fs::create_directories(path.parent_path());
  const mode_t mode = secret ? 0600 : 0644;
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, mode);
  if (fd < 0) throw InputError(fmt::format("{}: cannot create: {}", path.string(), std::strerror(errno)));
  bool ok = ::fchmod(fd, mode) == 0;  // an existing file keeps its mode through open()
  for (std::size_t done = 0; ok && done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  const int saved = errno;
  if (::close(fd) != 0) ok = false;
  if (!ok) throw InputError(fmt::format("{}: cannot write: {}", path.string(), std::strerror(saved)));
}

std::string bio_text(BIO* bio) {
  BUF_MEM* mem = nullptr;
  BIO_get_mem_ptr(bio, &mem);
  return mem ? std::string(mem->data, mem->length) : std::string();
}

std::string pem_of(X509* cert) {
  Bio out(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509(out.get(), cert)) fail("cannot write a certificate");
  return bio_text(out.get());
}

std::string pem_of(EVP_PKEY* key) {
  Bio out(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_PrivateKey(out.get(), key, nullptr, nullptr, 0, nullptr, nullptr)) fail("cannot write a key");
  return bio_text(out.get());
}

/// `document` signed as S/MIME, detached, with the text/plain header (`openssl smime -sign
/// -text`): Fast DDS 2.9.1 verifies with PKCS7_TEXT.
std::string smime_sign(const std::string& document, X509* signer, EVP_PKEY* key) {
  Bio in(BIO_new_mem_buf(document.data(), static_cast<int>(document.size())));
  const int flags = PKCS7_DETACHED | PKCS7_TEXT;
  Pkcs7 p7(PKCS7_sign(signer, key, nullptr, in.get(), flags));
  if (!p7) fail("cannot sign a document");
  Bio data(BIO_new_mem_buf(document.data(), static_cast<int>(document.size())));
  Bio out(BIO_new(BIO_s_mem()));
  if (!SMIME_write_PKCS7(out.get(), p7.get(), data.get(), flags)) fail("cannot write a signed document");
  return bio_text(out.get());
}

Cert read_cert(const std::string& path) {
  Bio in(BIO_new_file(path.c_str(), "r"));
  if (!in) throw InputError(fmt::format("{}: cannot be read", path));
  Cert cert(PEM_read_bio_X509(in.get(), nullptr, nullptr, nullptr));
  if (!cert) throw InputError(fmt::format("{}: not a PEM certificate ({})", path, openssl_error()));
  return cert;
}

Key read_key(const std::string& path) {
  Bio in(BIO_new_file(path.c_str(), "r"));
  if (!in) throw InputError(fmt::format("{}: cannot be read", path));
  Key key(PEM_read_bio_PrivateKey(in.get(), nullptr, nullptr, nullptr));
  if (!key) throw InputError(fmt::format("{}: not a PEM private key ({})", path, openssl_error()));
  return key;
}

/// The certificate's subject in RFC 2253 form, as Fast DDS 2.9.1 prints it.
std::string rfc2253_of(X509* cert) {
  Bio out(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(out.get(), X509_get_subject_name(cert), 0, XN_FLAG_RFC2253);
  return bio_text(out.get());
}

/// "A=x, B=y" -> {"A=x", "B=y"}: the order matters (as in Fast DDS 2.9.1), spaces do not.
std::vector<std::string> name_parts(const std::string& name) {
  std::vector<std::string> parts;
  std::size_t from = 0;
  while (from <= name.size()) {
    std::size_t to = name.find(',', from);
    if (to == std::string::npos) to = name.size();
    std::string part = name.substr(from, to - from);
    part.erase(0, part.find_first_not_of(' '));
    part.erase(part.find_last_not_of(' ') + 1);
    parts.push_back(part);
    from = to + 1;
  }
  return parts;
}

std::string time_text(const ASN1_TIME* t) {
  Bio out(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(out.get(), t);
  return bio_text(out.get());
}

/// The verified content of an S/MIME document signed by `ca`; throws InputError naming the file.
std::string verified_content(const std::string& path, X509* ca, const std::string& ca_path, std::time_t now) {
  Bio in(BIO_new_file(path.c_str(), "r"));
  if (!in) throw InputError(fmt::format("{}: cannot be read", path));
  BIO* raw_data = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &raw_data));
  Bio data(raw_data);
  if (!p7) throw InputError(fmt::format("{}: not an S/MIME signed document ({})", path, openssl_error()));
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  X509_VERIFY_PARAM_set_time(X509_STORE_get0_param(store.get()), now);
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), data.get(), out.get(), PKCS7_TEXT) != 1) {
    throw InputError(fmt::format("{}: its signature does not verify against {} ({})", path, ca_path, openssl_error()));
  }
  return bio_text(out.get());
}

/// A DDS-Security XML document's <dds> root, for the OMG schema `xsd`.
tinyxml2::XMLElement* dds_root(tinyxml2::XMLDocument& doc, const char* xsd) {
  doc.InsertEndChild(doc.NewDeclaration());
  auto* dds = doc.NewElement("dds");
  dds->SetAttribute("xmlns:xsi", "http://www.w3.org/2001/XMLSchema-instance");
  dds->SetAttribute("xsi:noNamespaceSchemaLocation", (std::string("http://www.omg.org/spec/DDS-SECURITY/20170901/") + xsd).c_str());
  doc.InsertEndChild(dds);
  return dds;
}

/// <domains> 0 ... 230: every domain id RTPS maps to ports but the last two. Cyclone DDS's
/// access control refuses a governance or permissions document that names an id above 230
/// ("Can not parse governance file"), so a Cyclone participant holding one of our identities
/// could not start; secure domains are 0 ... 230.
void add_all_domains(tinyxml2::XMLElement* parent) {
  auto* range = parent->InsertNewChildElement("domains")->InsertNewChildElement("id_range");
  range->InsertNewChildElement("min")->SetText(0);
  range->InsertNewChildElement("max")->SetText(kMaxSecureDomain);
}

std::string governance_xml() {
  tinyxml2::XMLDocument doc;
  auto* dds = dds_root(doc, "omg_shared_ca_governance.xsd");
  auto* rule = dds->InsertNewChildElement("domain_access_rules")->InsertNewChildElement("domain_rule");
  add_all_domains(rule);
  // Only authenticated participants with valid permissions join; discovery and liveliness
  // are encrypted, and so is every topic's data and metadata.
  rule->InsertNewChildElement("allow_unauthenticated_participants")->SetText("false");
  rule->InsertNewChildElement("enable_join_access_control")->SetText("true");
  rule->InsertNewChildElement("discovery_protection_kind")->SetText("ENCRYPT");
  rule->InsertNewChildElement("liveliness_protection_kind")->SetText("ENCRYPT");
  rule->InsertNewChildElement("rtps_protection_kind")->SetText("NONE");
  auto* topic = rule->InsertNewChildElement("topic_access_rules")->InsertNewChildElement("topic_rule");
  topic->InsertNewChildElement("topic_expression")->SetText("*");
  topic->InsertNewChildElement("enable_discovery_protection")->SetText("true");
  topic->InsertNewChildElement("enable_liveliness_protection")->SetText("true");
  topic->InsertNewChildElement("enable_read_access_control")->SetText("true");
  topic->InsertNewChildElement("enable_write_access_control")->SetText("true");
  topic->InsertNewChildElement("metadata_protection_kind")->SetText("ENCRYPT");
  topic->InsertNewChildElement("data_protection_kind")->SetText("ENCRYPT");
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

void add_rules(tinyxml2::XMLElement* allow, const char* kind, const std::vector<TopicGrant>& grants) {
  // One block per partition: a block without <partitions> covers the default partition only.
  std::map<std::string, std::vector<std::string>> by_partition;
  for (const auto& g : grants) by_partition[g.partition].push_back(g.topic);
  for (const auto& [partition, topics] : by_partition) {
    auto* block = allow->InsertNewChildElement(kind);
    auto* t = block->InsertNewChildElement("topics");
    for (const auto& topic : topics) t->InsertNewChildElement("topic")->SetText(topic.c_str());
    if (!partition.empty()) block->InsertNewChildElement("partitions")->InsertNewChildElement("partition")->SetText(partition.c_str());
  }
}

std::string permissions_xml(const std::string& role, const std::string& host, const PkiOptions& o) {
  const RoleGrants grants = o.grants ? *o.grants : grants_of(role);
  tinyxml2::XMLDocument doc;
  auto* dds = dds_root(doc, "omg_shared_ca_permissions.xsd");
  auto* grant = dds->InsertNewChildElement("permissions")->InsertNewChildElement("grant");
  grant->SetAttribute("name", (role + "." + host).c_str());
  grant->InsertNewChildElement("subject_name")->SetText(subject_of(role, host, o.organization).c_str());
  const std::time_t from = std::time(nullptr) - static_cast<std::time_t>(o.backdate_days) * 86400 - kClockSlack_s;
  auto* validity = grant->InsertNewChildElement("validity");
  validity->InsertNewChildElement("not_before")->SetText(iso_time(from).c_str());
  validity->InsertNewChildElement("not_after")
      ->SetText(iso_time(from + kClockSlack_s + static_cast<std::time_t>(o.days) * 86400).c_str());
  auto* allow = grant->InsertNewChildElement("allow_rule");
  add_all_domains(allow);
  add_rules(allow, "publish", grants.publish);
  add_rules(allow, "subscribe", grants.subscribe);
  grant->InsertNewChildElement("default")->SetText("DENY");
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

void issue_identity(const fs::path& dir, const std::string& role, const std::string& host, const PkiOptions& o,
                    X509* identity_ca, EVP_PKEY* identity_key, X509* permissions_ca, EVP_PKEY* permissions_key) {
  check_host_name(host);
  grants_of(role);
  const Key key = make_key();
  const Cert cert = make_cert(o.organization, role + "." + host, key.get(), identity_ca, identity_key, o.days,
                              o.backdate_days, false);
  const fs::path out = dir / "hosts" / host / role;
  const std::string permissions = permissions_xml(role, host, o);
  write_file(out / "cert.pem", pem_of(cert.get()));
  write_file(out / "key.pem", pem_of(key.get()), true);
  write_file(out / "permissions.xml", permissions);
  write_file(out / "permissions.p7s", smime_sign(permissions, permissions_ca, permissions_key));
}

}  // namespace

const std::vector<std::string>& secure_roles() {
  static const std::vector<std::string> roles = {"farm", "atmosphere", "glider", "worker", "detector", "subscriber"};
  return roles;
}

RoleGrants grants_of(const std::string& role) {
  const auto& all = all_grants();
  const auto it = all.find(role);
  if (it == all.end()) throw InputError(fmt::format("role '{}' is none of farm, atmosphere, glider, worker, detector, subscriber", role));
  return it->second;
}

std::string subject_of(const std::string& role, const std::string& host, const std::string& organization) {
  return fmt::format("CN={}.{},O={}", role, host, organization);
}

void pki_init(const std::string& dir_text, const PkiOptions& options) {
  const fs::path dir(dir_text);
  if (fs::exists(dir / kIdentityCa) || fs::exists(dir / "ca")) {
    throw InputError(fmt::format("{}: already holds a PKI; use another folder, or `updraft pki issue` for one more identity", dir_text));
  }
  if (options.days < 1 || options.days > 36500) throw InputError(fmt::format("--days {}: allowed 1 ... 36500", options.days));
  auto hosts = options.hosts.empty() ? std::vector<std::string>{host_name()} : options.hosts;
  for (const auto& h : hosts) check_host_name(h);
  // The CAs outlive what they sign by their own validity (ten times it, at least ten years).
  const int ca_days = std::max(3650, 10 * options.days);
  // Each PKI's CAs have names of their own, so that another PKI's certificate is "not
  // issued here", not a signature that fails under a CA of the same name.
  unsigned char tag[4];
  if (RAND_bytes(tag, sizeof tag) != 1) throw std::runtime_error("no random bytes for the CA names (RAND_bytes)");
  const std::string id = fmt::format("{:02x}{:02x}{:02x}{:02x}", tag[0], tag[1], tag[2], tag[3]);
  const Key identity_key = make_key();
  const Cert identity_ca = make_cert(options.organization, "updraft identity CA " + id, identity_key.get(), nullptr,
                                     nullptr, ca_days, options.backdate_days, true);
  const Key permissions_key = make_key();
  const Cert permissions_ca = make_cert(options.organization, "updraft permissions CA " + id, permissions_key.get(),
                                        nullptr, nullptr, ca_days, options.backdate_days, true);
  write_file(dir / "ca" / "identity_ca.key", pem_of(identity_key.get()), true);
  write_file(dir / "ca" / "permissions_ca.key", pem_of(permissions_key.get()), true);
  write_file(dir / kIdentityCa, pem_of(identity_ca.get()));
  write_file(dir / kPermissionsCa, pem_of(permissions_ca.get()));
  const std::string governance = governance_xml();
  write_file(dir / "governance.xml", governance);
  write_file(dir / kGovernance, smime_sign(governance, permissions_ca.get(), permissions_key.get()));
  for (const auto& host : hosts) {
    for (const auto& role : secure_roles()) {
      issue_identity(dir, role, host, options, identity_ca.get(), identity_key.get(), permissions_ca.get(), permissions_key.get());
    }
  }
}

void pki_issue(const std::string& dir_text, const std::string& role, const std::string& host, const PkiOptions& options) {
  const fs::path dir(dir_text);
  const Cert identity_ca = read_cert((dir / kIdentityCa).string());
  const Cert permissions_ca = read_cert((dir / kPermissionsCa).string());
  const Key identity_key = read_key((dir / "ca" / "identity_ca.key").string());
  const Key permissions_key = read_key((dir / "ca" / "permissions_ca.key").string());
  issue_identity(dir, role, host.empty() ? host_name() : host, options, identity_ca.get(), identity_key.get(),
                 permissions_ca.get(), permissions_key.get());
}

SecurityFiles security_files(const std::string& dir_text, const std::string& role, const std::string& host) {
  grants_of(role);
  const fs::path dir(dir_text);
  const fs::path own = dir / "hosts" / (host.empty() ? host_name() : host) / role;
  return {(dir / kIdentityCa).string(),      (own / "cert.pem").string(), (own / "key.pem").string(),
          (dir / kPermissionsCa).string(), (dir / kGovernance).string(), (own / "permissions.p7s").string()};
}

std::optional<SecurityFiles> security_for(const std::string& dir, const std::string& role, const std::string& host) {
  if (dir.empty()) return std::nullopt;
  return security_files(dir, role, host);
}

void check_security_files(const SecurityFiles& f, std::chrono::system_clock::time_point now_point) {
  const std::time_t now = std::chrono::system_clock::to_time_t(now_point);
  for (const auto* path : {&f.identity_ca, &f.identity_certificate, &f.private_key, &f.permissions_ca, &f.governance,
                           &f.permissions}) {
    if (!fs::is_regular_file(*path)) throw InputError(fmt::format("{}: not found (made by `updraft pki init`?)", *path));
  }
  const Cert identity_ca = read_cert(f.identity_ca);
  const Cert cert = read_cert(f.identity_certificate);
  const Key key = read_key(f.private_key);
  const Cert permissions_ca = read_cert(f.permissions_ca);
  {
    Store store(X509_STORE_new());
    X509_STORE_add_cert(store.get(), identity_ca.get());
    StoreCtx ctx(X509_STORE_CTX_new());
    X509_STORE_CTX_init(ctx.get(), store.get(), cert.get(), nullptr);
    X509_STORE_CTX_set_time(ctx.get(), 0, now);
    if (X509_verify_cert(ctx.get()) != 1) {
      const int err = X509_STORE_CTX_get_error(ctx.get());
      std::string detail;
      if (err == X509_V_ERR_CERT_HAS_EXPIRED) detail = fmt::format(", not after {}", time_text(X509_get0_notAfter(cert.get())));
      if (err == X509_V_ERR_CERT_NOT_YET_VALID) detail = fmt::format(", not before {}", time_text(X509_get0_notBefore(cert.get())));
      openssl_error();
      throw InputError(fmt::format("{}: refused against {}: {}{}", f.identity_certificate, f.identity_ca,
                                   X509_verify_cert_error_string(err), detail));
    }
  }
  if (X509_check_private_key(cert.get(), key.get()) != 1) {
    openssl_error();
    throw InputError(fmt::format("{}: not the private key of {}", f.private_key, f.identity_certificate));
  }
  verified_content(f.governance, permissions_ca.get(), f.permissions_ca, now);
  const std::string permissions = verified_content(f.permissions, permissions_ca.get(), f.permissions_ca, now);
  tinyxml2::XMLDocument doc;
  // The verified content starts with the text/plain MIME header; the XML follows it.
  const auto xml_at = permissions.find("<?xml");
  if (xml_at == std::string::npos || doc.Parse(permissions.c_str() + xml_at) != tinyxml2::XML_SUCCESS) {
    throw InputError(fmt::format("{}: the signed content is not XML", f.permissions));
  }
  const std::string subject = rfc2253_of(cert.get());
  const auto* grants = doc.FirstChildElement("dds") ? doc.FirstChildElement("dds")->FirstChildElement("permissions") : nullptr;
  std::vector<std::string> named;
  for (const auto* g = grants ? grants->FirstChildElement("grant") : nullptr; g; g = g->NextSiblingElement("grant")) {
    const auto* s = g->FirstChildElement("subject_name");
    const std::string granted = s && s->GetText() ? s->GetText() : "";
    named.push_back(granted);
    if (name_parts(granted) != name_parts(subject)) continue;
    const auto* v = g->FirstChildElement("validity");
    const auto from = v ? parse_iso_time(v->FirstChildElement("not_before") ? v->FirstChildElement("not_before")->GetText() : nullptr) : std::nullopt;
    const auto to = v ? parse_iso_time(v->FirstChildElement("not_after") ? v->FirstChildElement("not_after")->GetText() : nullptr) : std::nullopt;
    if (!from || !to) throw InputError(fmt::format("{}: the grant of {} has no valid <validity>", f.permissions, subject));
    if (now < *from || now > *to) {
      throw InputError(fmt::format("{}: the grant of {} is valid {} ... {} (UTC), not now", f.permissions, subject,
                                   iso_time(*from), iso_time(*to)));
    }
    return;
  }
  throw InputError(fmt::format("{}: grants {}, not the subject of {} ({}; names must match in order)", f.permissions,
                               named.empty() ? std::string("nobody") : fmt::format("{}", fmt::join(named, "; ")),
                               f.identity_certificate, subject));
}

std::vector<std::pair<std::string, std::string>> security_properties(const SecurityFiles& f) {
  auto file = [](const std::string& p) { return "file://" + fs::absolute(p).string(); };
  return {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", file(f.identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", file(f.identity_certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", file(f.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", file(f.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", file(f.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", file(f.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
}

}  // namespace updraft::dds
