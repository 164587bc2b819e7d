// The embedded server: a pong-server on a thread of the test process, reached over inproc://
// by clients in its Context, as bootstrap-agent runs without --server.

#include "embedded/embedded_server.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "pong/client/client.h"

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
