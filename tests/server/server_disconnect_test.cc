// Dead clients over the real pong-server binary: the worlds of a client process killed with
// SIGKILL are closed within seconds of its connection closing (--disconnect-grace), while a
// client that reconnects with the same routing id within the grace, or stays connected and
// idle, keeps its worlds.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "client/conformance/wire_connection.h"
#include "pong/client/client.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"

namespace {

using pong::conformance::WireConnection;
using pong::testing::Connect;
using pong::testing::ServerProcess;
using pong::testing::StartServer;
using Clock = std::chrono::steady_clock;

// The ids of every open world, as an operator lists them.
std::vector<uint64_t> OpenWorlds(pong::client::Client& observer) {
  auto list = observer.ListWorlds(/*all_clients=*/true);
  EXPECT_TRUE(list.ok()) << list.status().message();
  std::vector<uint64_t> ids;
  if (list.ok()) {
    for (const auto& w : list->worlds()) ids.push_back(w.world_id());
  }
  return ids;
}

bool Contains(const std::vector<uint64_t>& ids, uint64_t id) {
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

// A world_holder process: creates `worlds` worlds on `endpoint`, then waits to be killed.
class WorldHolder {
 public:
  WorldHolder(const std::string& endpoint, int worlds) {
    int out[2];
    if (pipe(out) != 0) return;
    pid_ = fork();
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      const std::string count = std::to_string(worlds);
      execl(PONG_WORLD_HOLDER_BINARY, "world_holder", "--server", endpoint.c_str(), "--worlds",
            count.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    close(out[1]);
    FILE* lines = fdopen(out[0], "r");
    unsigned long long id;
    while (static_cast<int>(ids_.size()) < worlds && std::fscanf(lines, "%llu", &id) == 1) {
      ids_.push_back(id);
    }
    std::fclose(lines);
  }
  ~WorldHolder() { Kill(); }
  void Kill() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  const std::vector<uint64_t>& ids() const { return ids_; }

 private:
  pid_t pid_ = -1;
  std::vector<uint64_t> ids_;
};

TEST(Disconnect, AKilledClientsWorldsAreClosedWithinSeconds) {
  // The default grace (5 s); 20 s is the bound a loaded machine still meets.
  auto server = StartServer({"--idle-timeout", "600"});
  auto observer = Connect(server);
  const uint64_t own = observer.CreateWorld({}, 1)->world_id();
  WorldHolder holder(server.endpoint(), 3);
  ASSERT_EQ(holder.ids().size(), 3u);
  for (uint64_t id : holder.ids()) EXPECT_TRUE(Contains(OpenWorlds(observer), id));

  holder.Kill();
  const auto killed = Clock::now();
  std::vector<uint64_t> open = OpenWorlds(observer);
  while (open.size() > 1 && Clock::now() - killed < std::chrono::seconds(20)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    open = OpenWorlds(observer);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - killed).count();
  EXPECT_EQ(open, std::vector<uint64_t>{own}) << "after " << seconds << " s";
  EXPECT_LT(seconds, 20);
  EXPECT_GE(seconds, 4) << "not before the grace period of 5 s";
  auto list = observer.ListWorlds(true);
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->worlds_reaped(), 3u);
}

// The reply to `request` over a raw connection, or an empty Response when none came.
pong::v1::Response Ask(WireConnection& connection, pong::v1::Request& request) {
  return connection.Call(request).value_or(pong::v1::Response{});
}

TEST(Disconnect, AClientThatReconnectsWithItsRoutingIdKeepsItsWorlds) {
  // The grace leaves the reconnect seconds of margin on a loaded or sanitized machine.
  auto server = StartServer({"--disconnect-grace", "3"});
  auto observer = Connect(server);
  zmq::context_t context(1);
  uint64_t id = 0;
  {
    // A raw DEALER with a fixed routing id, as a Lazy Pirate client reconnects.
    WireConnection first(context, server.endpoint(), zmq::socket_type::dealer, 5000, {},
                         "pirate-7");
    pong::v1::Request create;
    create.set_request_id(1);
    create.mutable_create_world()->set_seed(3);
    id = Ask(first, create).create_world().spec().world_id();
    ASSERT_NE(id, 0u);
  }  // the connection closes
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  WireConnection second(context, server.endpoint(), zmq::socket_type::dealer, 5000, {}, "pirate-7");
  pong::v1::Request reset;
  reset.set_request_id(2);
  reset.mutable_reset()->set_world_id(id);
  EXPECT_TRUE(Ask(second, reset).has_observation()) << "the world survived the reconnect";
  // Connected and idle for twice the grace: the world stays.
  std::this_thread::sleep_for(std::chrono::seconds(6));
  EXPECT_TRUE(Contains(OpenWorlds(observer), id));
  pong::v1::Request step;
  step.set_request_id(3);
  step.mutable_step()->set_world_id(id);
  step.mutable_step()->set_action(pong::v1::ACTION_UP);
  EXPECT_EQ(Ask(second, step).observation().step(), 1u);
}

TEST(Disconnect, TheHandshakeAdvertisesTheGraceAndTheHeartbeat) {
  auto server = StartServer({"--disconnect-grace", "2.5", "--heartbeat-interval", "0.5"});
  auto client = Connect(server);
  EXPECT_EQ(client.server_info().disconnect_grace_ms(), 2500u);
  EXPECT_EQ(client.server_info().heartbeat_interval_ms(), 500u);
  // The suites run at the thread count PONG_SERVER_THREADS gives pong-server's --threads.
  if (const char* threads = std::getenv("PONG_SERVER_THREADS"); threads != nullptr) {
    EXPECT_EQ(client.server_info().threads(), static_cast<uint32_t>(std::atoi(threads)));
  }
}

TEST(Disconnect, NoGraceMeansWorldsWaitForTheIdleTimeout) {
  auto server = StartServer({"--disconnect-grace", "0"});
  auto observer = Connect(server);
  WorldHolder holder(server.endpoint(), 1);
  ASSERT_EQ(holder.ids().size(), 1u);
  holder.Kill();
  std::this_thread::sleep_for(std::chrono::seconds(2));
  EXPECT_TRUE(Contains(OpenWorlds(observer), holder.ids()[0]));
}

}  // namespace
