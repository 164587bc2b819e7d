// ConnectionTracker: a client is expired a grace period after its last connection closed,
// unless a message from it arrives first; descriptors the kernel reuses are told apart.

#include "server/connection_tracker.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

namespace {

using pong::server::ConnectionTracker;
using std::chrono::milliseconds;

constexpr milliseconds kGrace{1000};
const ConnectionTracker::Clock::time_point kT0{};

TEST(ConnectionTracker, ExpiresAClientOnceTheGraceAfterItsLastDisconnect) {
  ConnectionTracker tracker(kGrace);
  tracker.OnMessage("a", 7, "connection:a");
  tracker.OnDisconnected(7, kT0);
  EXPECT_EQ(tracker.orphaned_clients(), 1u);
  EXPECT_TRUE(tracker.TakeExpired(kT0 + kGrace - milliseconds(1)).empty());
  EXPECT_EQ(tracker.TakeExpired(kT0 + kGrace), std::vector<std::string>{"connection:a"});
  EXPECT_TRUE(tracker.TakeExpired(kT0 + 10 * kGrace).empty()) << "expired once";
}

TEST(ConnectionTracker, AConnectedClientNeverExpires) {
  ConnectionTracker tracker(kGrace);
  tracker.OnMessage("a", 7, "connection:a");
  EXPECT_TRUE(tracker.TakeExpired(kT0 + 100 * kGrace).empty());
  EXPECT_EQ(tracker.connections(), 1u);
}

TEST(ConnectionTracker, AReconnectWithTheSameRoutingIdWithinTheGraceKeepsTheClient) {
  ConnectionTracker tracker(kGrace);
  tracker.OnMessage("pirate", 7, "connection:pirate");
  tracker.OnDisconnected(7, kT0);
  EXPECT_TRUE(tracker.Rebinds("pirate", 9));
  tracker.OnMessage("pirate", 9, "connection:pirate");
  EXPECT_EQ(tracker.orphaned_clients(), 0u);
  EXPECT_TRUE(tracker.TakeExpired(kT0 + 10 * kGrace).empty());
}

TEST(ConnectionTracker, AHandoverToANewConnectionIgnoresTheOldOnesClose) {
  ConnectionTracker tracker(kGrace);
  tracker.OnMessage("pirate", 7, "connection:pirate");
  tracker.OnMessage("pirate", 9, "connection:pirate");  // took over the routing id
  tracker.OnDisconnected(7, kT0);                       // the old connection closes later
  EXPECT_EQ(tracker.orphaned_clients(), 0u);
  EXPECT_TRUE(tracker.TakeExpired(kT0 + 10 * kGrace).empty());
  tracker.OnDisconnected(9, kT0);
  EXPECT_EQ(tracker.TakeExpired(kT0 + kGrace), std::vector<std::string>{"connection:pirate"});
}

TEST(ConnectionTracker, AKeyWithSeveralConnectionsExpiresWhenTheLastCloses) {
  ConnectionTracker tracker(kGrace);
  tracker.OnMessage("one", 7, "curve:KEY");
  tracker.OnMessage("two", 8, "curve:KEY");
  tracker.OnDisconnected(7, kT0);
  EXPECT_TRUE(tracker.TakeExpired(kT0 + 10 * kGrace).empty());
  tracker.OnDisconnected(8, kT0 + kGrace);
  EXPECT_TRUE(tracker.TakeExpired(kT0 + kGrace).empty());
  EXPECT_EQ(tracker.TakeExpired(kT0 + 2 * kGrace), std::vector<std::string>{"curve:KEY"});
}

TEST(ConnectionTracker, AReusedDescriptorBelongsToItsNewConnection) {
  ConnectionTracker tracker(kGrace);
  tracker.OnMessage("a", 7, "connection:a");
  // a's connection closed unseen and the kernel gave its descriptor to b.
  EXPECT_TRUE(tracker.Rebinds("b", 7));
  tracker.OnMessage("b", 7, "connection:b");
  EXPECT_EQ(tracker.connections(), 1u);
  EXPECT_EQ(tracker.orphaned_clients(), 1u) << "a is gone";
  tracker.OnDisconnected(7, kT0);  // b's connection closes
  EXPECT_EQ(tracker.orphaned_clients(), 2u);
}

TEST(ConnectionTracker, RebindsOnlyForANewDescriptor) {
  ConnectionTracker tracker(kGrace);
  EXPECT_TRUE(tracker.Rebinds("a", 7));
  tracker.OnMessage("a", 7, "connection:a");
  EXPECT_FALSE(tracker.Rebinds("a", 7));
  EXPECT_TRUE(tracker.Rebinds("a", 8));
  EXPECT_TRUE(tracker.Rebinds("b", 7));
}

TEST(ConnectionTracker, ACloseOfAnUnknownDescriptorChangesNothing) {
  ConnectionTracker tracker(kGrace);
  tracker.OnMessage("a", 7, "connection:a");
  tracker.OnDisconnected(3, kT0);
  EXPECT_EQ(tracker.connections(), 1u);
  EXPECT_EQ(tracker.orphaned_clients(), 0u);
}

}  // namespace
