// Networked tests of the server's security: CURVE authentication and encryption of requests and
// stream, world ownership, per-client quotas and unguessable world ids, over the real
// pong-server binary on free loopback ports.

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "client/conformance/wire_connection.h"
#include "pong/client/client.h"
#include "pong/client/request_channel.h"
#include "pong/client/stream_subscriber.h"
#include "pong/keys/curve_key.h"
#include "server/world_ids.h"
#include "server/world_service.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_path.h"
#include "tests/support/test_client.h"

namespace {

using pong::client::Client;
using pong::client::ClientOptions;
using pong::conformance::WireConnection;
using pong::testing::Connect;
using pong::testing::StartServer;
using Clock = std::chrono::steady_clock;

// Key pairs written by pong::keys as pong-keygen writes them: the server's, two authorized
// clients (alice, bob; bob is an operator) and one unknown to the server (mallory).
class Keys {
 public:
  Keys() : dir_(pong::testing::UniqueTempPath("pong-keys")) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "clients");
    std::filesystem::create_directories(dir_ / "operators");
    for (const char* name : {"server", "alice", "bob", "mallory"}) {
      auto pair = pong::keys::GenerateKeyPair();
      EXPECT_TRUE(pair.ok());
      pairs_[name] = *pair;
      EXPECT_TRUE(pong::keys::WriteKeyPair((dir_ / name).string(), *pair).ok());
    }
    std::ofstream(dir_ / "clients" / "alice.pub") << pairs_["alice"].public_key << "\n";
    std::ofstream(dir_ / "clients" / "bob.pub") << "# bob, an operator\n"
                                                << pairs_["bob"].public_key << "\n";
    std::ofstream(dir_ / "operators" / "bob.pub") << pairs_["bob"].public_key << "\n";
  }
  ~Keys() { std::filesystem::remove_all(dir_); }

  std::vector<std::string> ServerArgs() const {
    return {"--curve-secret-key", (dir_ / "server.key").string(),
            "--authorized-keys",  (dir_ / "clients").string(),
            "--operator-keys",    (dir_ / "operators").string()};
  }
  // Options of client `name` that trusts `server_name`'s public key as the server's.
  ClientOptions Options(const std::string& name, const std::string& server_name = "server",
                        int timeout_ms = 5000) const {
    ClientOptions options;
    options.timeout_ms = timeout_ms;
    options.server_public_key = pairs_.at(server_name).public_key;
    options.client_secret_key = pairs_.at(name).secret_key;
    return options;
  }
  std::string Path(const std::string& file) const { return (dir_ / file).string(); }
  // The keys of client `name` for a raw connection (client/conformance/wire_connection.h).
  pong::conformance::CurveClientKeys Curve(const std::string& name) const {
    return {pairs_.at("server").public_key, pairs_.at(name).public_key, pairs_.at(name).secret_key};
  }

 private:
  std::filesystem::path dir_;
  std::map<std::string, pong::keys::KeyPair> pairs_;
};

TEST(CurveTest, AuthorizedClientIsServedOverCurve) {
  const Keys keys;
  auto server = StartServer(keys.ServerArgs());
  auto alice = Connect(server, keys.Options("alice"));
  EXPECT_TRUE(alice.server_info().authenticated());
  auto spec = alice.CreateWorld({}, 7);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  ASSERT_TRUE(alice.Reset(spec->world_id()).ok());
  auto obs = alice.Step(spec->world_id(), pong::client::Action::kUp);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->step, 1u);
}

TEST(CurveTest, KeyFilesLoadAsTheToolsLoadThem) {
  const Keys keys;
  auto server = StartServer(keys.ServerArgs());
  ClientOptions options;
  ASSERT_TRUE(
      pong::client::LoadCurveKeys(keys.Path("server.pub"), keys.Path("alice.key"), options).ok());
  auto alice = Connect(server, options);
  EXPECT_TRUE(alice.server_info().authenticated());
  EXPECT_EQ(pong::client::LoadCurveKeys(keys.Path("server.pub"), "", options).code(),
            p2p::StatusCode::kInvalidArgument);
}

// A refused client sees silence; it must get the clear error after one timeout, never hang and
// never retry. The bound is twice the timeout: a second attempt would cross it, while the margin
// of one timeout absorbs a loaded or sanitized machine's socket set-up and teardown.
constexpr int kRefusedTimeoutMs = 3000;

void ExpectRefused(const pong::testing::ServerProcess& server, const ClientOptions& options,
                   const std::string& expected_text) {
  const auto start = Clock::now();
  auto client = Client::Connect(server.endpoint(), options);
  const auto waited = Clock::now() - start;
  ASSERT_FALSE(client.ok());
  EXPECT_EQ(client.status().code(), p2p::StatusCode::kUnavailable);
  EXPECT_NE(client.status().message().find(expected_text), std::string::npos)
      << client.status().message();
  EXPECT_NE(client.status().message().find(server.endpoint()), std::string::npos);
  EXPECT_LT(waited, std::chrono::milliseconds(2 * options.timeout_ms));
}

TEST(CurveTest, PlainClientIsRefused) {
  const Keys keys;
  auto server = StartServer(keys.ServerArgs());
  ClientOptions plain;
  plain.timeout_ms = kRefusedTimeoutMs;
  ExpectRefused(server, plain, "server unavailable at");
}

TEST(CurveTest, WrongServerKeyGivesTheClearErrorWithinTheTimeout) {
  const Keys keys;
  auto server = StartServer(keys.ServerArgs());
  ExpectRefused(server, keys.Options("alice", /*server_name=*/"mallory", kRefusedTimeoutMs),
                "authentication failed or server unreachable at");
}

TEST(CurveTest, UnknownClientKeyGivesTheClearErrorWithinTheTimeout) {
  const Keys keys;
  auto server = StartServer(keys.ServerArgs());
  ExpectRefused(server, keys.Options("mallory", "server", kRefusedTimeoutMs),
                "authentication failed or server unreachable at");
}

// Whether a line of `text` holds both `a` and `b`.
bool LineWith(const std::string& text, const std::string& a, const std::string& b) {
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(a) != std::string::npos && line.find(b) != std::string::npos) return true;
  }
  return false;
}

// What the file at `path` holds once `done` holds for it, or after 10 s.
std::string WaitForLog(const std::string& path,
                       const std::function<bool(const std::string&)>& done) {
  std::string text;
  for (const auto deadline = Clock::now() + std::chrono::seconds(10); Clock::now() < deadline;) {
    std::ifstream in(path);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (done(text)) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return text;
}

// Each kind of refused handshake is logged at warn, saying why and what to do, on the request
// and on the stream socket, and every one is counted in ListWorlds. A plain client shows as a
// mechanism mismatch, or as a connection closed during its handshake when the client saw the
// mismatch first: both lines say it may be a plain client.
TEST(CurveTest, RefusedHandshakesAreLoggedAndCounted) {
  const Keys keys;
  const std::string log = keys.Path("server.log");
  auto server = StartServer(keys.ServerArgs(), /*stderr_path=*/"", /*stdout_path=*/log);
  ClientOptions plain;
  plain.timeout_ms = 1000;
  EXPECT_FALSE(Client::Connect(server.endpoint(), plain).ok());
  EXPECT_FALSE(Client::Connect(server.endpoint(), keys.Options("alice", "mallory", 1000)).ok());
  EXPECT_FALSE(Client::Connect(server.endpoint(), keys.Options("mallory", "server", 1000)).ok());
  auto spectator = pong::client::StreamSubscriber::Connect(server.stream_endpoint(), 1);
  ASSERT_TRUE(spectator.ok());
  const std::string plain_client = "a plain client (no CURVE keys)";
  const std::string text = WaitForLog(log, [&](const std::string& t) {
    return LineWith(t, " on " + server.stream_endpoint() + ":", plain_client) ||
           LineWith(t, " on " + server.stream_endpoint() + " closed", plain_client);
  });
  const auto logged = [&](const std::string& endpoint, const std::string& what) {
    return LineWith(text, "refused a connection on " + endpoint + ": ", what) ||
           LineWith(text, "a connection on " + endpoint + " closed during its handshake", what);
  };
  EXPECT_TRUE(logged(server.stream_endpoint(), plain_client)) << text;
  EXPECT_TRUE(logged(server.endpoint(), plain_client)) << text;
  EXPECT_TRUE(LineWith(text, "refused a connection on " + server.endpoint() + ": ",
                       "a CURVE client with another --server-public-key"))
      << text;
  EXPECT_NE(text.find("is not in --authorized-keys"), std::string::npos) << text;
  EXPECT_EQ(text.find(keys.Options("mallory").client_secret_key), std::string::npos);
  auto alice = Connect(server, keys.Options("alice"));
  auto list = alice.ListWorlds();
  ASSERT_TRUE(list.ok()) << list.status().message();
  EXPECT_GE(list->handshakes_failed(), 4u);
}

// What pong-server printed when it exited at start with `args`; empty if it started.
std::string StartupError(const Keys& keys, const std::vector<std::string>& args) {
  const std::string log = keys.Path("startup.log");
  auto server = pong::testing::ServerProcess::Start(args, /*stderr_path=*/"", /*stdout_path=*/log);
  if (server.ok()) return {};
  std::ifstream in(log);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A public key file given for a secret key is refused at start, naming it and the file
// expected; so is a secret key of another pair than the PREFIX.pub beside it. Clients too.
TEST(CurveTest, PublicKeyFileForTheSecretKeyIsRefused) {
  const Keys keys;
  const auto start_with = [&](const std::string& secret) {
    return StartupError(keys,
                        {"--curve-secret-key", secret, "--authorized-keys", keys.Path("clients")});
  };
  std::string error = start_with(keys.Path("server.pub"));
  EXPECT_NE(error.find("'" + keys.Path("server.pub") + "' is a public key file"), std::string::npos)
      << error;
  EXPECT_NE(error.find("give the secret key, '" + keys.Path("server.key") + "'"), std::string::npos)
      << error;
  // The public key under another name, beside its PREFIX.pub.
  const std::string server_public = keys.Options("alice").server_public_key;
  std::ofstream(keys.Path("copy.key")) << server_public << "\n";
  std::ofstream(keys.Path("copy.pub")) << server_public << "\n";
  error = start_with(keys.Path("copy.key"));
  EXPECT_NE(error.find("holds the public key of '" + keys.Path("copy.pub") + "'"),
            std::string::npos)
      << error;
  // alice's secret key beside the server's public key: two pairs.
  std::ofstream(keys.Path("mixed.key")) << keys.Options("alice").client_secret_key << "\n";
  std::ofstream(keys.Path("mixed.pub")) << server_public << "\n";
  error = start_with(keys.Path("mixed.key"));
  EXPECT_NE(error.find("the two files are of different pairs"), std::string::npos) << error;

  ClientOptions options;
  const p2p::Status client =
      pong::client::LoadCurveKeys(keys.Path("server.pub"), keys.Path("alice.pub"), options);
  EXPECT_EQ(client.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_NE(client.message().find("give the secret key, '" + keys.Path("alice.key") + "'"),
            std::string::npos)
      << client.message();
}

// Steps `world` until `subscriber` receives a frame or `steps` steps passed.
bool ReceivesFrames(Client& owner, uint64_t world, pong::client::StreamSubscriber& subscriber,
                    int steps = 100) {
  if (!owner.Reset(world).ok()) return false;
  for (int i = 0; i < steps; ++i) {
    auto obs = owner.Step(world, pong::client::Action::kSteady);
    if (!obs.ok()) return false;
    if (obs->episode_over() && !owner.Reset(world).ok()) return false;
    if (subscriber.Next(20)) return true;
  }
  return false;
}

TEST(CurveTest, StreamSubscribersNeedAuthorizedKeys) {
  const Keys keys;
  auto server = StartServer(keys.ServerArgs());
  auto alice = Connect(server, keys.Options("alice"));
  const uint64_t world = alice.CreateWorld({}, 3)->world_id();
  // bob watches alice's world: spectating is open to every authorized key.
  auto bob =
      pong::client::StreamSubscriber::Connect(server.stream_endpoint(), world, keys.Options("bob"));
  ASSERT_TRUE(bob.ok());
  EXPECT_TRUE(ReceivesFrames(alice, world, *bob));
  auto plain = pong::client::StreamSubscriber::Connect(server.stream_endpoint(), world);
  auto mallory = pong::client::StreamSubscriber::Connect(server.stream_endpoint(), world,
                                                         keys.Options("mallory"));
  ASSERT_TRUE(plain.ok() && mallory.ok());
  EXPECT_FALSE(ReceivesFrames(alice, world, *plain, 30));
  EXPECT_FALSE(ReceivesFrames(alice, world, *mallory, 30));
}

// The wire error of `request` sent by `client` (ERROR_CODE_UNSPECIFIED when it succeeded).
pong::v1::Error WireError(Client& client, pong::v1::Request request) {
  pong::client::RequestChannel channel(client);
  EXPECT_TRUE(channel.Send(request).ok());
  auto response = channel.Receive();
  EXPECT_TRUE(response.ok());
  return response.ok() ? response->error() : pong::v1::Error();
}

// Every call that names another client's world is refused with PERMISSION_DENIED.
void ExpectOthersDenied(Client& other, uint64_t world) {
  std::vector<pong::v1::Request> requests(4);
  requests[0].mutable_reset()->set_world_id(world);
  requests[1].mutable_step()->set_world_id(world);
  requests[1].mutable_step()->set_action(pong::v1::ACTION_UP);
  requests[2].mutable_close_world()->set_world_id(world);
  requests[3].mutable_get_ground_truth()->set_world_id(world);
  for (const auto& request : requests) {
    const pong::v1::Error error = WireError(other, request);
    EXPECT_EQ(error.code(), pong::v1::ERROR_CODE_PERMISSION_DENIED) << request.DebugString();
    EXPECT_NE(error.message().find("belongs to another client"), std::string::npos)
        << error.message();
  }
  auto list = other.ListWorlds();
  ASSERT_TRUE(list.ok());
  for (const auto& w : list->worlds()) EXPECT_NE(w.world_id(), world);
}

TEST(OwnershipTest, CurveKeysOwnTheirWorldsAcrossConnections) {
  const Keys keys;
  auto args = keys.ServerArgs();
  args.emplace_back("--ground-truth");
  auto server = StartServer(args);
  auto alice = Connect(server, keys.Options("alice"));
  auto bob = Connect(server, keys.Options("bob"));
  const uint64_t world = alice.CreateWorld({}, 1)->world_id();
  ASSERT_TRUE(alice.Reset(world).ok());
  ExpectOthersDenied(bob, world);
  // The same key on a second connection is the same client.
  auto alice_again = Connect(server, keys.Options("alice"));
  EXPECT_TRUE(alice_again.Step(world, pong::client::Action::kDown).ok());
  auto own = alice_again.ListWorlds();
  ASSERT_TRUE(own.ok());
  ASSERT_EQ(own->worlds_size(), 1);
  EXPECT_EQ(own->worlds(0).world_id(), world);
  EXPECT_TRUE(own->worlds(0).owned());
  EXPECT_GT(own->permission_denied(), 0u);
  // Listing every client's worlds is an operator's request: bob's key is one, alice's is not.
  pong::v1::Request list_all;
  list_all.mutable_list_worlds()->set_all_clients(true);
  EXPECT_EQ(WireError(alice, list_all).code(), pong::v1::ERROR_CODE_PERMISSION_DENIED);
  auto all = bob.ListWorlds(/*all_clients=*/true);
  ASSERT_TRUE(all.ok()) << all.status().message();
  ASSERT_EQ(all->worlds_size(), 1);
  EXPECT_FALSE(all->worlds(0).owned());
  EXPECT_TRUE(alice.CloseWorld(world).ok());
}

TEST(OwnershipTest, PlainConnectionsOwnTheirWorlds) {
  auto server = StartServer({"--ground-truth"});
  auto first = pong::testing::Connect(server);
  auto second = pong::testing::Connect(server);
  EXPECT_FALSE(first.server_info().authenticated());
  const uint64_t world = first.CreateWorld({}, 1)->world_id();
  ASSERT_TRUE(first.Reset(world).ok());
  ExpectOthersDenied(second, world);
  EXPECT_TRUE(first.Step(world, pong::client::Action::kUp).ok());
  // Without CURVE every client is local and may list all worlds (spectators find them so).
  auto all = second.ListWorlds(/*all_clients=*/true);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->worlds_size(), 1);
}

TEST(QuotaTest, ClientWorldCountIsLimitedPerClient) {
  auto server = StartServer({"--max-client-worlds", "2"});
  auto first = pong::testing::Connect(server);
  EXPECT_EQ(first.server_info().max_client_worlds(), 2u);
  ASSERT_TRUE(first.CreateWorld({}, 1).ok());
  const uint64_t second_world = first.CreateWorld({}, 2)->world_id();
  const auto refused = first.CreateWorld({}, 3);
  EXPECT_EQ(refused.status().code(), p2p::StatusCode::kResourceExhausted);
  EXPECT_NE(refused.status().message().find("--max-client-worlds"), std::string::npos)
      << refused.status().message();
  // Another client is not locked out, and closing a world frees a slot.
  auto other = pong::testing::Connect(server);
  EXPECT_TRUE(other.CreateWorld({}, 4).ok());
  ASSERT_TRUE(first.CloseWorld(second_world).ok());
  EXPECT_TRUE(first.CreateWorld({}, 5).ok());
}

TEST(QuotaTest, ClientWorldMemoryIsLimitedPerClient) {
  const uint64_t one_world =
      pong::server::WorldMemoryBytes(300, 200, pong::v1::FRAME_ENCODING_PACKED_BITS);
  const uint64_t quota = 65536;  // the flag's least value: one world fits, two do not
  ASSERT_LE(one_world, quota);
  ASSERT_GT(2 * one_world, quota);
  auto server = StartServer({"--max-client-world-memory", std::to_string(quota)});
  auto client = pong::testing::Connect(server);
  EXPECT_EQ(client.server_info().max_client_world_memory_bytes(), quota);
  ASSERT_TRUE(client.CreateWorld({}, 1).ok());
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->client_world_memory_bytes(), one_world);
  const auto refused = client.CreateWorld({}, 2);
  EXPECT_EQ(refused.status().code(), p2p::StatusCode::kResourceExhausted);
  EXPECT_NE(refused.status().message().find("--max-client-world-memory"), std::string::npos)
      << refused.status().message();
  EXPECT_TRUE(pong::testing::Connect(server).CreateWorld({}, 3).ok());
}

TEST(WorldIdTest, IdsAreDistinctNonZeroAndNotSequential) {
  auto server = StartServer();
  auto client = pong::testing::Connect(server);
  std::vector<uint64_t> ids;
  for (int i = 0; i < 32; ++i) {
    auto spec = client.CreateWorld({}, 1);
    ASSERT_TRUE(spec.ok());
    ids.push_back(spec->world_id());
    ASSERT_TRUE(client.CloseWorld(spec->world_id()).ok());  // a closed id is never reused
  }
  const std::set<uint64_t> distinct(ids.begin(), ids.end());
  EXPECT_EQ(distinct.size(), ids.size());
  EXPECT_EQ(distinct.count(0), 0u);
  int small_steps = 0;
  for (size_t i = 1; i < ids.size(); ++i) {
    const uint64_t gap = ids[i] > ids[i - 1] ? ids[i] - ids[i - 1] : ids[i - 1] - ids[i];
    if (gap < (uint64_t{1} << 32)) ++small_steps;
  }
  EXPECT_LE(small_steps, 1);  // random 64-bit ids are 2^32 apart but with chance 2^-31
}

TEST(WorldIdTest, SipHashMatchesTheReferenceVector) {
  // Aumasson and Bernstein's key 00..0f and the 8-byte message 00..07.
  const std::array<uint64_t, 2> key = {0x0706050403020100ull, 0x0f0e0d0c0b0a0908ull};
  EXPECT_EQ(pong::server::SipHash24(key, 0x0706050403020100ull), 0x93f5f5799a932462ull);
}

// A routing id stays with the key that first used it. While alice's connection is open, bob
// (another authorized key) connecting with her routing id takes none of her replies, and she
// loses none; once she is gone, bob's requests with her id are refused (logged, counted) for as
// long as her key keeps it, and she gets it back when she reconnects.
TEST(CurveTest, ARoutingIdStaysWithTheKeyThatFirstUsedIt) {
  const Keys keys;
  auto server_args = keys.ServerArgs();
  server_args.insert(server_args.end(), {"--disconnect-grace", "30"});
  auto server = StartServer(server_args);
  zmq::context_t context(1);
  const std::string kId = "victim-7";
  constexpr int kResets = 40;
  uint64_t world = 0;
  {
    WireConnection alice(context, server.endpoint(), zmq::socket_type::dealer, 5000,
                         keys.Curve("alice"), kId);
    pong::v1::Request create;
    create.mutable_create_world()->set_seed(5);
    create.mutable_create_world()->set_encoding(pong::v1::FRAME_ENCODING_BYTES);
    // 1 MiB replies: more of them than the socket buffers hold are still in the server when
    // bob connects.
    create.mutable_create_world()->mutable_config()->set_width(1024);
    create.mutable_create_world()->mutable_config()->set_height(1024);
    const auto created = alice.Call(create);
    ASSERT_TRUE(created && created->has_create_world());
    world = created->create_world().spec().world_id();
    for (int i = 0; i < kResets; ++i) {
      pong::v1::Request reset;
      reset.mutable_reset()->set_world_id(world);
      alice.Send(reset);
    }
    WireConnection bob(context, server.endpoint(), zmq::socket_type::dealer, 1500,
                       keys.Curve("bob"), kId);
    pong::v1::Request handshake;
    handshake.mutable_handshake()->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
    bob.Send(handshake);
    while (const auto reply = bob.Receive()) {
      EXPECT_FALSE(reply->has_observation()) << "bob received one of alice's observations";
    }
    for (int i = 0; i < kResets; ++i) {
      const auto reply = alice.Receive();
      ASSERT_TRUE(reply.has_value()) << "alice lost reply " << i + 1 << " of " << kResets;
      ASSERT_TRUE(reply->has_observation());
      EXPECT_EQ(reply->observation().world_id(), world);
    }
  }  // alice's connection closes
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  {
    WireConnection bob(context, server.endpoint(), zmq::socket_type::dealer, 5000,
                       keys.Curve("bob"), kId);
    pong::v1::Request reset;
    reset.mutable_reset()->set_world_id(world);
    const auto refused = bob.Call(reset);
    ASSERT_TRUE(refused.has_value());
    ASSERT_TRUE(refused->has_error());
    EXPECT_EQ(refused->error().code(), pong::v1::ERROR_CODE_PERMISSION_DENIED);
    EXPECT_NE(refused->error().message().find("routing id"), std::string::npos)
        << refused->error().message();
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  WireConnection alice(context, server.endpoint(), zmq::socket_type::dealer, 5000,
                       keys.Curve("alice"), kId);
  pong::v1::Request reset;
  reset.mutable_reset()->set_world_id(world);
  const auto again = alice.Call(reset);
  ASSERT_TRUE(again.has_value());
  EXPECT_TRUE(again->has_observation()) << "alice is served with her routing id again";
  pong::v1::Request list;
  list.mutable_list_worlds();
  const auto listed = alice.Call(list);
  ASSERT_TRUE(listed && listed->has_list_worlds());
  EXPECT_GE(listed->list_worlds().permission_denied(), 1u) << "the refusal is counted";
}

}  // namespace
