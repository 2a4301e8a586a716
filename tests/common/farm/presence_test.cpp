// Membership by instance: joins, losses and returns, and how long a role has been absent.
#include "farm/presence.h"

#include <gtest/gtest.h>

using namespace updraft::farm;
using namespace std::chrono_literals;

namespace {

Member glider(const std::string& instance) { return {Role::kGlider, "glider-1", instance, "h", 1, 1}; }

TEST(PresenceBook, JoinLoseAndComeBack) {
  PresenceBook book;
  const Time t0{};
  EXPECT_EQ(book.seen(glider("a"), t0), PresenceBook::Change::kJoined);
  EXPECT_EQ(book.seen(glider("a"), t0), PresenceBook::Change::kNone);
  EXPECT_EQ(book.alive_count(Role::kGlider), 1u);
  EXPECT_EQ(book.lost("a", t0 + 1s), PresenceBook::Change::kLost);
  EXPECT_EQ(book.lost("a", t0 + 2s), PresenceBook::Change::kNone);
  EXPECT_EQ(book.absent_since(Role::kGlider), t0 + 1s);
  EXPECT_EQ(book.alive("a", t0 + 3s), PresenceBook::Change::kBack);
  EXPECT_EQ(book.absent_since(Role::kGlider), std::nullopt);
}

TEST(PresenceBook, ARoleIsAbsentOnlyWhenItsLastMemberIsLost) {
  PresenceBook book;
  const Time t0{};
  book.seen(glider("a"), t0);
  book.seen(glider("b"), t0);
  book.lost("a", t0 + 1s);
  EXPECT_EQ(book.absent_since(Role::kGlider), std::nullopt);
  book.lost("b", t0 + 5s);
  EXPECT_EQ(book.absent_since(Role::kGlider), t0 + 5s);
  ASSERT_EQ(book.alive_of(Role::kGlider).size(), 0u);
  // A successor under the same name is another member.
  EXPECT_EQ(book.seen(glider("c"), t0 + 6s), PresenceBook::Change::kJoined);
  EXPECT_FALSE(book.is_alive("a"));
  EXPECT_TRUE(book.is_alive("c"));
}

TEST(PresenceBook, AliveMembersComeInTheOrderTheyJoined) {
  PresenceBook book;
  const Time t0{};
  for (const char* i : {"z", "m", "a"}) book.seen(glider(i), t0);
  const auto alive = book.alive_of(Role::kGlider);
  ASSERT_EQ(alive.size(), 3u);
  EXPECT_EQ(alive[0]->instance, "z");
  EXPECT_EQ(alive[2]->instance, "a");
  EXPECT_EQ(role_of(3), Role::kWorker);
  EXPECT_EQ(role_of(9), std::nullopt);
}

}  // namespace
