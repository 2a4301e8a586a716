// The PKI that `updraft pki` makes, and the checks every secure process runs before Fast
// DDS (which says only "Cannot create participant due to initialization error"): each bad
// file is named with its reason. No DDS traffic.
#include "dds/security.h"

#include "dds/participant.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "support/subprocess.h"
#include "util/error.h"

namespace {

namespace dds = updraft::dds;
namespace fs = std::filesystem;
using updraft::InputError;
using updraft::test::read_file;
using updraft::test::TempDir;
using ::testing::HasSubstr;

/// The message check_security_files throws, or "" when the files are good.
std::string refusal(const dds::SecurityFiles& f,
                    std::chrono::system_clock::time_point now = std::chrono::system_clock::now()) {
  try {
    dds::check_security_files(f, now);
    return "";
  } catch (const InputError& e) {
    return e.what();
  }
}

class Pki : public ::testing::Test {
 protected:
  /// GIVEN a PKI for two hosts
  void SetUp() override {
    dir_ = tmp_.path() + "/pki";
    dds::PkiOptions o;
    o.hosts = {"h1", "h2"};
    dds::pki_init(dir_, o);
  }
  TempDir tmp_;
  std::string dir_;
};

TEST_F(Pki, GovernanceAndPermissionsGrantDomainsUpTo230AndASecureParticipantAboveIsRefused) {
  // Cyclone DDS refuses a governance or permissions document naming an id above 230.
  for (const std::string& f : {dir_ + "/governance.xml", dir_ + "/hosts/h1/subscriber/permissions.xml"}) {
    EXPECT_THAT(read_file(f), HasSubstr("<min>0</min>")) << f;
    EXPECT_THAT(read_file(f), HasSubstr("<max>230</max>")) << f;
  }
  const auto files = dds::security_files(dir_, "worker", "h1");
  try {
    dds::Participant p(231, std::string(UPDRAFT_SOURCE_DIR) + "/deploy/dds/profiles.xml", "w", &files);
    ADD_FAILURE() << "a secure participant was made on domain 231";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("DDS domain 231: secure processes run on domains 0 ... 230"));
  }
}

TEST_F(Pki, EveryRoleOnEveryHostHasGoodFilesAndTheCaKeysStayApart) {
  for (const char* host : {"h1", "h2"})
    for (const auto& role : dds::secure_roles()) EXPECT_EQ(refusal(dds::security_files(dir_, role, host)), "") << role << host;
  EXPECT_TRUE(fs::exists(dir_ + "/ca/identity_ca.key"));
  EXPECT_EQ(fs::status(dir_ + "/ca/identity_ca.key").permissions() & fs::perms::others_read, fs::perms::none);
  EXPECT_EQ(fs::status(dir_ + "/hosts/h1/worker/key.pem").permissions() & fs::perms::group_read, fs::perms::none);
  EXPECT_NE(read_file(dir_ + "/identity_ca.pem"), read_file(dir_ + "/permissions_ca.pem")) << "two CAs, not one";
  // Signed as `openssl smime -sign -text` does: detached, with the text/plain header inside.
  EXPECT_THAT(read_file(dir_ + "/governance.p7s"), HasSubstr("multipart/signed"));
  EXPECT_THAT(read_file(dir_ + "/governance.xml"), HasSubstr("<enable_join_access_control>true"));
  EXPECT_THAT(read_file(dir_ + "/governance.xml"), HasSubstr("<data_protection_kind>ENCRYPT"));
  EXPECT_THAT(read_file(dir_ + "/hosts/h2/farm/permissions.xml"), HasSubstr("<subject_name>CN=farm.h2,O=updraft</subject_name>"));
  EXPECT_THROW(dds::pki_init(dir_, {}), InputError) << "a second init over the first";
}

TEST_F(Pki, EachRoleMayWriteOnlyItsOwnTopics) {
  auto publishes = [](const std::string& role) {
    std::set<std::string> out;
    for (const auto& g : dds::grants_of(role).publish) out.insert(g.topic);
    return out;
  };
  EXPECT_TRUE(publishes("farm").count("updraft/work_orders"));
  EXPECT_TRUE(publishes("farm").count("updraft/sweep_progress"));
  EXPECT_TRUE(publishes("worker").count("updraft/run_results"));
  EXPECT_TRUE(publishes("atmosphere").count("updraft/air_samples"));
  EXPECT_TRUE(publishes("glider").count("updraft/flight_states"));
  EXPECT_TRUE(publishes("detector").count("updraft/detections"));
  EXPECT_TRUE(publishes("subscriber").empty());
  for (const auto& role : dds::secure_roles()) {
    if (role != "worker") {
      EXPECT_FALSE(publishes(role).count("updraft/run_results")) << role;
    }
    if (role != "farm") {
      EXPECT_FALSE(publishes(role).count("updraft/work_orders")) << role;
    }
    if (role != "farm") {
      EXPECT_FALSE(publishes(role).count("updraft/sweep_progress")) << role;
    }
    if (role != "detector") {
      EXPECT_FALSE(publishes(role).count("updraft/detections")) << role;
    }
  }
  std::set<std::string> reads;
  for (const auto& g : dds::grants_of("subscriber").subscribe) reads.insert(g.topic);
  EXPECT_EQ(reads, (std::set<std::string>{"updraft/detections", "updraft/thermals", "rt/updraft/detections",
                                          "rt/updraft/thermals", "updraft/sweep_progress", "updraft/live/flight_states",
                                          "updraft/live/thermal_field", "updraft/live/air"}));
  // Under ROS 2's names the detector writes the same two topics, and nobody else does.
  EXPECT_TRUE(publishes("detector").count("rt/updraft/detections"));
  EXPECT_TRUE(publishes("detector").count("rt/updraft/thermals"));
  for (const auto& role : dds::secure_roles())
    if (role != "detector") {
      EXPECT_FALSE(publishes(role).count("rt/updraft/detections")) << role;
    }
  EXPECT_THROW(dds::grants_of("admin"), InputError);
}

TEST(PkiFiles, KeysAreTheOwnersAloneWhateverTheUmaskAndWhatWasThere) {
  // GIVEN no umask at all
  TempDir tmp;
  const mode_t before = umask(0);
  const std::string dir = tmp.path() + "/pki";
  dds::PkiOptions o;
  o.hosts = {"h1"};
  // WHEN a PKI is made, and one identity issued again over a key left readable by everyone
  dds::pki_init(dir, o);
  const std::string worker_key = dir + "/hosts/h1/worker/key.pem";
  const std::string old_key = read_file(worker_key);
  fs::permissions(worker_key, fs::perms::all);
  dds::pki_issue(dir, "worker", "h1", o);
  umask(before);
  // THEN every private key is 0600 and every other file 0644
  std::size_t keys = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const auto mode = e.status().permissions();
    const bool key = e.path().extension() == ".key" || e.path().filename() == "key.pem";
    keys += key ? 1 : 0;
    EXPECT_EQ(mode, key ? fs::perms::owner_read | fs::perms::owner_write
                        : fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read)
        << e.path();
  }
  EXPECT_EQ(keys, 2u + dds::secure_roles().size());  // the two CAs' and one per role
  EXPECT_NE(read_file(worker_key), old_key) << "issued again: a new key";
}

TEST_F(Pki, AnExpiredCertificateIsRefusedWithItsDate) {
  dds::PkiOptions o;
  o.days = 1;
  o.backdate_days = 10;
  dds::pki_issue(dir_, "worker", "h1", o);
  const std::string why = refusal(dds::security_files(dir_, "worker", "h1"));
  EXPECT_THAT(why, HasSubstr("hosts/h1/worker/cert.pem: refused against"));
  EXPECT_THAT(why, HasSubstr("identity_ca.pem: certificate has expired, not after"));
  // A fresh issue makes it good again.
  dds::pki_issue(dir_, "worker", "h1", {});
  EXPECT_EQ(refusal(dds::security_files(dir_, "worker", "h1")), "");
}

TEST_F(Pki, ACertificateOfAForeignCaIsRefused) {
  const std::string other = tmp_.path() + "/other";
  dds::PkiOptions o;
  o.hosts = {"h1"};
  dds::pki_init(other, o);
  for (const char* f : {"cert.pem", "key.pem"}) {
    fs::copy_file(other + "/hosts/h1/worker/" + f, dir_ + "/hosts/h1/worker/" + f, fs::copy_options::overwrite_existing);
  }
  const std::string why = refusal(dds::security_files(dir_, "worker", "h1"));
  EXPECT_THAT(why, HasSubstr("hosts/h1/worker/cert.pem: refused against"));
  EXPECT_THAT(why, HasSubstr("unable to get local issuer certificate"));
}

TEST_F(Pki, AnotherRolesKeyOrPermissionsOrATamperedDocumentIsNamed) {
  auto files = dds::security_files(dir_, "worker", "h1");
  files.private_key = dir_ + "/hosts/h1/farm/key.pem";
  EXPECT_THAT(refusal(files), HasSubstr("farm/key.pem: not the private key of"));
  files = dds::security_files(dir_, "worker", "h1");
  files.permissions = dir_ + "/hosts/h1/farm/permissions.p7s";
  EXPECT_THAT(refusal(files), HasSubstr("farm/permissions.p7s: grants CN=farm.h1,O=updraft, not the subject of"));
  EXPECT_THAT(refusal(files), HasSubstr("(CN=worker.h1,O=updraft; names must match in order)"));
  // Permissions whose signed text was changed (a topic added by hand) no longer verify.
  std::string signed_text = read_file(dir_ + "/hosts/h1/worker/permissions.p7s");
  const auto at = signed_text.find("updraft/run_results");
  ASSERT_NE(at, std::string::npos);
  signed_text.replace(at, 19, "updraft/work_orders");
  std::ofstream(dir_ + "/hosts/h1/worker/permissions.p7s") << signed_text;
  EXPECT_THAT(refusal(dds::security_files(dir_, "worker", "h1")),
              HasSubstr("worker/permissions.p7s: its signature does not verify against"));
  // Governance signed by the identity CA instead of the permissions CA.
  files = dds::security_files(dir_, "farm", "h1");
  files.permissions_ca = dir_ + "/identity_ca.pem";
  EXPECT_THAT(refusal(files), HasSubstr("governance.p7s: its signature does not verify against"));
  files = dds::security_files(dir_, "farm", "h3");
  EXPECT_THAT(refusal(files), HasSubstr("hosts/h3/farm/cert.pem: not found"));
}

TEST_F(Pki, PermissionsOutsideTheirValidityAreRefused) {
  const auto files = dds::security_files(dir_, "farm", "h1");
  const auto in_two_years = std::chrono::system_clock::now() + std::chrono::hours(24 * 730);
  // The certificate (365 days) expires first.
  EXPECT_THAT(refusal(files, in_two_years), HasSubstr("certificate has expired"));
  dds::PkiOptions o;
  o.days = 1000;
  dds::pki_issue(dir_, "farm", "h1", o);
  EXPECT_EQ(refusal(files, in_two_years), "");
  const auto before = std::chrono::system_clock::now() - std::chrono::hours(48);
  EXPECT_THAT(refusal(files, before), HasSubstr("certificate is not yet valid"));
}

TEST(PkiProperties, TheBuiltinPluginsWithFileUris) {
  const auto props = dds::security_properties(dds::security_files("/x", "farm", "h1"));
  std::map<std::string, std::string> m(props.begin(), props.end());
  EXPECT_EQ(m["dds.sec.auth.plugin"], "builtin.PKI-DH");
  EXPECT_EQ(m["dds.sec.access.plugin"], "builtin.Access-Permissions");
  EXPECT_EQ(m["dds.sec.crypto.plugin"], "builtin.AES-GCM-GMAC");
  EXPECT_EQ(m["dds.sec.auth.builtin.PKI-DH.identity_certificate"], "file:///x/hosts/h1/farm/cert.pem");
  EXPECT_EQ(m["dds.sec.access.builtin.Access-Permissions.governance"], "file:///x/governance.p7s");
}

}  // namespace
