// The embedded server: a pong-server on a thread of the test process, reached over inproc://
// by clients in its Context, as bootstrap-agent runs without --server.

#include "embedded/embedded_server.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "pong/client/client.h"
#include "pong/common/rng.h"

namespace {

using pong::client::Client;
using pong::client::Context;
using pong::server::EmbeddedServer;

EmbeddedServer Start() {
  auto server = EmbeddedServer::Start(Context());
  EXPECT_TRUE(server.ok()) << server.status().message();
  return std::move(server).value();
}

TEST(EmbeddedServer, ServesClientsOfItsContext) {
  const EmbeddedServer server = Start();
  EXPECT_TRUE(server.endpoint().starts_with("inproc://")) << server.endpoint();
  auto client = Client::Connect(server.endpoint(), {.context = server.context()});
  ASSERT_TRUE(client.ok()) << client.status().message();
  EXPECT_EQ(client->server_info().server_name(), "pong-server (embedded)");
  auto spec = client->CreateWorld({}, 3);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  ASSERT_TRUE(client->Reset(spec->world_id()).ok());
  auto obs = client->Step(spec->world_id(), pong::client::Action::kUp);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->step, 1u);
  EXPECT_EQ(obs->frame().width(), 300);
}

TEST(EmbeddedServer, EachClientsWorldsShareAShardOfTheirOwn) {
  // A shard per core, and each client's worlds in one shard, so that clients stepping their
  // own worlds on their own threads do not wait for each other.
  const EmbeddedServer server = Start();
  auto a = Client::Connect(server.endpoint(), {.context = server.context()});
  auto b = Client::Connect(server.endpoint(), {.context = server.context()});
  ASSERT_TRUE(a.ok() && b.ok());
  const uint64_t shards = a->server_info().threads();
  EXPECT_EQ(shards, std::clamp(std::thread::hardware_concurrency(), 1u, 64u));
  std::set<uint64_t> a_shards, b_shards;
  for (int i = 0; i < 6; ++i) {
    auto in_a = a->CreateWorld({}, static_cast<uint64_t>(i));
    auto in_b = b->CreateWorld({}, static_cast<uint64_t>(i));
    ASSERT_TRUE(in_a.ok() && in_b.ok());
    a_shards.insert(in_a->world_id() % shards);
    b_shards.insert(in_b->world_id() % shards);
  }
  EXPECT_EQ(a_shards.size(), 1u);
  EXPECT_EQ(b_shards.size(), 1u);
  if (shards >= 2) {
    EXPECT_NE(*a_shards.begin(), *b_shards.begin());
  }
}

// Plays 3 worlds of seeds `seed`..`seed` + 2 for 300 steps of seeded random actions on its
// own client of `server`, each reset when its episode ends; a digest of every frame and reward.
std::string Play(const EmbeddedServer& server, uint64_t seed) {
  auto client = Client::Connect(server.endpoint(), {.context = server.context()});
  EXPECT_TRUE(client.ok()) << client.status().message();
  std::vector<uint64_t> worlds;
  for (uint64_t k = 0; k < 3; ++k) {
    auto spec = client->CreateWorld({}, seed + k);
    EXPECT_TRUE(spec.ok() && client->Reset(spec->world_id()).ok());
    worlds.push_back(spec->world_id());
  }
  p2p::Rng rng(seed);
  std::string digest;
  pong::client::Observation obs;
  for (int t = 0; t < 300; ++t) {
    for (uint64_t world : worlds) {
      const auto action = static_cast<pong::client::Action>(rng.UniformInt(3));
      const p2p::Status s = client->Step(world, action, obs);
      if (!s.ok()) return "step failed: " + s.message();
      const auto bytes = obs.frame().bytes();
      digest += std::to_string(std::hash<std::string_view>{}(
                    std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()))) +
                (obs.reward > 0   ? "+"
                 : obs.reward < 0 ? "-"
                                  : ".");
      if (obs.episode_over() && !client->Reset(world).ok()) return "reset failed";
    }
  }
  return digest;
}

TEST(EmbeddedServer, ClientsOnTwoThreadsGetWhatEachGetsAlone) {
  // Requests of clients on different threads run at once (on different shards): each still
  // sees exactly what it sees with the server to itself.
  std::string alone_a, alone_b;
  {
    const EmbeddedServer server = Start();
    alone_a = Play(server, 1);
  }
  {
    const EmbeddedServer server = Start();
    alone_b = Play(server, 2);
  }
  const EmbeddedServer server = Start();
  std::string together_a, together_b;
  std::thread other([&] { together_b = Play(server, 2); });
  together_a = Play(server, 1);
  other.join();
  EXPECT_EQ(together_a, alone_a);
  EXPECT_EQ(together_b, alone_b);
  EXPECT_NE(alone_a, alone_b);
}

TEST(EmbeddedServer, EachServerHasItsOwnEndpoint) {
  const EmbeddedServer a = Start();
  const EmbeddedServer b = Start();
  EXPECT_NE(a.endpoint(), b.endpoint());
}

TEST(EmbeddedServer, UnreachableFromAnotherContext) {
  const EmbeddedServer server = Start();
  auto client = Client::Connect(server.endpoint(), {.timeout_ms = 200, .context = Context()});
  ASSERT_FALSE(client.ok());
  EXPECT_EQ(client.status().code(), p2p::StatusCode::kUnavailable);
  EXPECT_NE(client.status().message().find(server.endpoint()), std::string::npos);
}

TEST(EmbeddedServer, ClientsOutlivingItTimeOut) {
  std::optional<EmbeddedServer> server = Start();
  auto client =
      Client::Connect(server->endpoint(), {.timeout_ms = 200, .context = server->context()});
  ASSERT_TRUE(client.ok()) << client.status().message();
  server.reset();
  EXPECT_EQ(client->ListWorlds().status().code(), p2p::StatusCode::kUnavailable);
}

}  // namespace
