// Presence partitions: a watch of some roles matches only their writers.
#include "dds/presence.h"

#include "dds/security.h"
#include "support/subprocess.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <string>
#include <thread>

namespace {

using namespace std::chrono_literals;
using updraft::dds::Participant;
using updraft::dds::PresenceEvent;
using updraft::farm::Role;

constexpr int kPresenceDomain = 186;

struct Seen {
  std::mutex mutex;
  std::condition_variable cv;
  std::set<std::string> names;
  void add(const PresenceEvent& e) {
    if (e.kind != PresenceEvent::Kind::kSeen) return;
    std::lock_guard lock(mutex);
    names.insert(e.member.name);
    cv.notify_all();
  }
  bool wait_for(const std::string& name, std::chrono::seconds timeout) {
    std::unique_lock lock(mutex);
    return cv.wait_for(lock, timeout, [&] { return names.count(name) > 0; });
  }
};

TEST(PresencePartitions, AWatchOfSomeRolesSeesOnlyThemAndADefaultReaderSeesEveryone) {
  const std::string profiles = updraft::dds::resolve_profiles_file("");
  Participant farm_p(kPresenceDomain, profiles, "farm");
  Participant worker_p(kPresenceDomain, profiles, "worker");
  Participant glider_p(kPresenceDomain, profiles, "glider");
  updraft::dds::Presence farm(farm_p, Role::kFarm, "the-farm", "s-1");
  updraft::dds::Presence worker(worker_p, Role::kWorker, "the-worker", "s-1");
  updraft::dds::Presence glider(glider_p, Role::kGlider, "the-glider", "s-1");
  updraft::dds::DropLog drops;
  Seen by_worker, by_farm;
  // As a worker watches: the farm, the atmosphere, the glider; not other workers.
  updraft::dds::PresenceWatch worker_watch(
      worker_p, "s-1", drops, [&](const PresenceEvent& e) { by_worker.add(e); },
      {Role::kFarm, Role::kAtmosphere, Role::kGlider});
  // As the farm and every tool read: the default partition.
  updraft::dds::PresenceWatch farm_watch(farm_p, "s-1", drops, [&](const PresenceEvent& e) { by_farm.add(e); });
  ASSERT_TRUE(by_farm.wait_for("the-worker", 20s));
  ASSERT_TRUE(by_farm.wait_for("the-glider", 20s));
  ASSERT_TRUE(by_farm.wait_for("the-farm", 20s));
  ASSERT_TRUE(by_worker.wait_for("the-farm", 20s));
  ASSERT_TRUE(by_worker.wait_for("the-glider", 20s));
  // Both worker-side samples came in: had the worker's own writer matched, its sample would be
  // in by now too (the same participant, the same TRANSIENT_LOCAL history).
  std::this_thread::sleep_for(300ms);
  std::lock_guard lock(by_worker.mutex);
  EXPECT_EQ(by_worker.names.count("the-worker"), 0u);
  EXPECT_EQ(drops.total(), 0u);
}

}  // namespace

namespace {

TEST(PresencePartitions, AnIdentityWhosePermissionsPredateThemStillAnnouncesAndWatches) {
  // GIVEN a worker identity issued with the grants of before the role partitions (presence
  // in the default partition only)
  updraft::test::TempDir tmp;
  const std::string pki = tmp.path() + "/pki";
  updraft::dds::PkiOptions o;
  o.hosts = {"h1"};
  updraft::dds::pki_init(pki, o);
  auto old = updraft::dds::grants_of("worker");
  for (auto* list : {&old.publish, &old.subscribe}) {
    list->erase(std::remove_if(list->begin(), list->end(),
                               [](const updraft::dds::TopicGrant& g) { return g.partition == "presence.*"; }),
                list->end());
  }
  ASSERT_EQ(old.publish.size() + 1, updraft::dds::grants_of("worker").publish.size()) << "one presence grant fewer";
  o.grants = old;
  updraft::dds::pki_issue(pki, "worker", "h1", o);
  const auto files = updraft::dds::security_files(pki, "worker", "h1");
  Participant p(kPresenceDomain + 1, updraft::dds::resolve_profiles_file(""), "old-worker", &files);
  // THEN its presence and its watch of three roles are made (in the default partition)
  // rather than refused ...
  updraft::dds::DropLog drops;
  Seen by_old;
  updraft::dds::Presence presence(p, Role::kWorker, "old", "s-1");
  updraft::dds::PresenceWatch watch(
      p, "s-1", drops, [&](const PresenceEvent& e) { by_old.add(e); }, {Role::kFarm, Role::kAtmosphere, Role::kGlider});
  // ... and work: a presence of a watched role, announced under these grants (the default
  // partition only), reaches the watch. (On this one participant: between two secure
  // participants the test would wait on a handshake, which Fast DDS 2.9.1 now and then leaves
  // hanging; the renewal that deals with that is the services', not this test's.)
  updraft::dds::Presence glider(p, Role::kGlider, "a-glider", "s-1");
  EXPECT_TRUE(by_old.wait_for("a-glider", 30s));
  EXPECT_EQ(drops.total(), 0u);
}

}  // namespace
