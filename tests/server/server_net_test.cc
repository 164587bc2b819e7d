// Networked tests: the real pong-server binary on free loopback ports, driven by the client
// library and by raw ZeroMQ sockets for the malformed input a client library would never send.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "pong/client/client.h"
#include "pong/client/frame_decoding.h"
#include "pong/client/stream_subscriber.h"
#include "pong/common/rng.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"
#include "tests/support/wire_peer.h"

namespace {

using pong::client::Action;
using pong::client::Client;
using pong::client::Observation;
using pong::testing::Connect;
using pong::testing::ServerProcess;
using pong::testing::StartServer;
using pong::testing::WirePeer;

uint64_t CreateWorld(Client& client, uint64_t seed, const pong::v1::WorldConfig& config = {}) {
  auto spec = client.CreateWorld(config, seed);
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  return spec->world_id();
}

Action RandomAction(p2p::Rng& rng) { return static_cast<Action>(rng.UniformInt(3)); }

TEST(Server, HandshakeReportsVersionNameAndCapabilities) {
  auto server = StartServer();
  auto client = Connect(server);
  const auto& info = client.server_info();
  EXPECT_EQ(info.protocol_version(), pong::v1::PROTOCOL_VERSION_1);
  EXPECT_EQ(info.server_name(), "pong-server");
  const std::vector<std::string> caps(info.capabilities().begin(), info.capabilities().end());
  EXPECT_NE(std::find(caps.begin(), caps.end(), "lockstep"), caps.end());
  EXPECT_NE(std::find(caps.begin(), caps.end(), "realtime"), caps.end());
  EXPECT_EQ(std::find(caps.begin(), caps.end(), "ground_truth"), caps.end());
  EXPECT_GT(info.max_message_bytes(), 0u);
}

TEST(Server, CreateReturnsTheSpec) {
  auto server = StartServer();
  auto client = Connect(server);
  auto spec = client.CreateWorld({}, 7);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_EQ(spec->width(), 300u);
  EXPECT_EQ(spec->height(), 200u);
  EXPECT_EQ(spec->encoding(), pong::v1::FRAME_ENCODING_PACKED_BITS);
  EXPECT_EQ(spec->actions_size(), 3);
  EXPECT_EQ(spec->max_steps(), 1000u);
  EXPECT_EQ(spec->reward_min(), -1);
  EXPECT_EQ(spec->reward_max(), 1);
  EXPECT_EQ(spec->config().paddle_height(), 30u);
  EXPECT_EQ(spec->stream_topic(), "world/" + std::to_string(spec->world_id()) + "/");
}

TEST(Server, PlaysThreeFullEpisodes) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t id = CreateWorld(client, 3);
  p2p::Rng rng(11);
  for (uint32_t episode = 1; episode <= 3; ++episode) {
    auto first = client.Reset(id);
    ASSERT_TRUE(first.ok()) << first.status().message();
    EXPECT_EQ(first->episode, episode);
    EXPECT_EQ(first->step, 0u);
    EXPECT_EQ(first->frame().bytes().size(), 7500u);
    Observation obs;
    uint32_t steps = 0;
    do {
      ASSERT_TRUE(client.Step(id, RandomAction(rng), obs).ok());
      ++steps;
      EXPECT_EQ(obs.step, steps);
      EXPECT_EQ(obs.episode, episode);
      if (obs.reward > 0) {
        EXPECT_EQ(obs.reward, 1) << "a paddle hit is worth +1";
      }
    } while (!obs.episode_over());
    EXPECT_LE(steps, 1000u);
    EXPECT_TRUE(obs.terminated != obs.truncated);
    if (obs.terminated) {
      EXPECT_EQ(obs.reward, -1);
    } else {
      EXPECT_EQ(steps, 1000u);
    }
  }
}

TEST(Server, SameSeedGivesTheSameFramesInTwoWorlds) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t a = CreateWorld(client, 42);
  const uint64_t b = CreateWorld(client, 42);
  const uint64_t c = CreateWorld(client, 43);
  ASSERT_TRUE(client.Reset(a).ok());
  ASSERT_TRUE(client.Reset(b).ok());
  ASSERT_TRUE(client.Reset(c).ok());
  p2p::Rng rng(5);
  Observation oa, ob, oc;
  bool c_differs = false;
  for (int i = 0; i < 300; ++i) {
    const Action act = RandomAction(rng);
    ASSERT_TRUE(client.Step(a, act, oa).ok());
    ASSERT_TRUE(client.Step(b, act, ob).ok());
    ASSERT_TRUE(client.Step(c, act, oc).ok());
    ASSERT_EQ(p2p::BitFrame(oa.frame()), p2p::BitFrame(ob.frame())) << "step " << i;
    ASSERT_EQ(oa.reward, ob.reward);
    ASSERT_EQ(oa.terminated, ob.terminated);
    c_differs |= p2p::BitFrame(oa.frame()) != p2p::BitFrame(oc.frame());
    if (oa.episode_over()) break;
  }
  EXPECT_TRUE(c_differs) << "a different seed should give a different puck path";
}

// FNV-1a over a frame's packed bytes, folded into `h`.
uint64_t HashFrame(uint64_t h, p2p::BitFrameView frame) {
  for (uint8_t b : frame.bytes()) h = (h ^ b) * 0x100000001b3ULL;
  return h;
}

TEST(Server, ServesEightConcurrentClientsWithFourWorldsEach) {
  auto server = StartServer();
  constexpr int kClients = 8;
  constexpr int kWorlds = 4;
  std::atomic<int> failures{0};
  // hashes[c][w]: the frames client c saw in its world w. Every client uses the same four
  // seeds and action scripts, interleaved with the other clients' traffic, so the hashes
  // of world w must agree across clients.
  std::vector<std::vector<uint64_t>> hashes(kClients, std::vector<uint64_t>(kWorlds, 0));
  std::vector<std::thread> threads;
  threads.reserve(kClients);
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      auto client = Client::Connect(server.endpoint());
      if (!client.ok()) {
        ++failures;
        return;
      }
      std::vector<uint64_t> ids;
      std::vector<p2p::Rng> scripts;
      for (int w = 0; w < kWorlds; ++w) {
        auto spec = client->CreateWorld({}, 100 + w);
        if (!spec.ok() || !client->Reset(spec->world_id()).ok()) {
          ++failures;
          return;
        }
        ids.push_back(spec->world_id());
        scripts.emplace_back(500 + w);
      }
      std::vector<Observation> obs(kWorlds);
      for (int i = 0; i < 200; ++i) {
        for (int w = 0; w < kWorlds; ++w) {
          if (obs[w].episode_over()) continue;
          if (!client->Step(ids[w], RandomAction(scripts[w]), obs[w]).ok()) ++failures;
          hashes[c][w] = HashFrame(hashes[c][w] * 31 + obs[w].step, obs[w].frame());
        }
      }
    });
  }
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  for (int c = 1; c < kClients; ++c) EXPECT_EQ(hashes[c], hashes[0]) << "client " << c;
  EXPECT_NE(hashes[0][0], hashes[0][1]);
  auto client = Connect(server);
  auto list = client.ListWorlds(/*all_clients=*/true);  // the other clients' worlds
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->worlds_size(), kClients * kWorlds);
  EXPECT_EQ(list->worlds_created(), static_cast<uint64_t>(kClients * kWorlds));
}

TEST(Server, StreamDeliversTheFramesOfTheSubscribedWorldOnly) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t watched = CreateWorld(client, 1);
  const uint64_t other = CreateWorld(client, 2);
  ASSERT_TRUE(client.Reset(watched).ok());
  ASSERT_TRUE(client.Reset(other).ok());
  auto sub = pong::client::StreamSubscriber::Connect(server.stream_endpoint(), watched);
  ASSERT_TRUE(sub.ok()) << sub.status().message();
  // A subscription takes a moment to reach the server; step until frames flow.
  Observation last;
  std::optional<pong::v1::StreamFrame> got;
  for (int i = 0; i < 200 && !got; ++i) {
    ASSERT_TRUE(client.Step(other, Action::kSteady, last).ok());
    ASSERT_TRUE(client.Step(watched, Action::kUp, last).ok());
    got = sub->Next(20);
  }
  ASSERT_TRUE(got.has_value()) << "no streamed frame arrived";
  int received = 1;
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(client.Step(other, Action::kSteady, last).ok());
    ASSERT_TRUE(client.Step(watched, Action::kDown, last).ok());
    auto frame = sub->Next(1000);
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->observation().world_id(), watched);
    EXPECT_EQ(frame->action(), pong::v1::ACTION_DOWN);
    EXPECT_EQ(frame->observation().step(), last.step);
    p2p::BitFrame decoded;
    ASSERT_TRUE(pong::client::DecodeFrame(frame->observation().frame(), decoded).ok());
    EXPECT_EQ(decoded, p2p::BitFrame(last.frame()));
    ++received;
  }
  EXPECT_EQ(received, 21);
}

// The port of a tcp:// endpoint, with its colon (":5555").
std::string PortOf(const std::string& endpoint) { return endpoint.substr(endpoint.rfind(':')); }

// The loopback names a user writes bind: tcp://localhost as 127.0.0.1, where the clients'
// tcp://localhost connects, for requests and the stream.
TEST(Server, BindsLocalhostWhereClientsOfLocalhostConnect) {
  auto started =
      ServerProcess::Start({"--bind", "tcp://localhost:*", "--stream", "tcp://localhost:*"});
  ASSERT_TRUE(started.ok()) << started.status().message();
  const ServerProcess& server = *started;
  EXPECT_TRUE(server.endpoint().starts_with("tcp://127.0.0.1:")) << server.endpoint();
  EXPECT_TRUE(server.stream_endpoint().starts_with("tcp://127.0.0.1:")) << server.stream_endpoint();
  auto client = Connect("tcp://localhost" + PortOf(server.endpoint()));
  const uint64_t id = CreateWorld(client, 1);
  ASSERT_TRUE(client.Reset(id).ok());
  auto sub = pong::client::StreamSubscriber::Connect(
      "tcp://localhost" + PortOf(server.stream_endpoint()), id);
  ASSERT_TRUE(sub.ok()) << sub.status().message();
  std::optional<pong::v1::StreamFrame> got;
  for (int i = 0; i < 200 && !got; ++i) {
    ASSERT_TRUE(client.Step(id, Action::kUp).ok());
    got = sub->Next(20);
  }
  EXPECT_TRUE(got.has_value()) << "no streamed frame arrived over tcp://localhost";
}

// tcp://[::1] binds the IPv6 loopback (ZeroMQ needs ZMQ_IPV6 for it), for requests and stream.
TEST(Server, BindsTheIpv6Loopback) {
  auto started = ServerProcess::Start({"--bind", "tcp://[::1]:*", "--stream", "tcp://[::1]:*"});
  ASSERT_TRUE(started.ok()) << started.status().message();
  const ServerProcess& server = *started;
  ASSERT_TRUE(server.endpoint().starts_with("tcp://[::1]:")) << server.endpoint();
  ASSERT_TRUE(server.stream_endpoint().starts_with("tcp://[::1]:")) << server.stream_endpoint();
  WirePeer peer(server.endpoint());
  pong::v1::Request request;
  request.mutable_create_world()->set_seed(1);
  const auto created = peer.Call(request);
  ASSERT_TRUE(created.has_value() && created->has_create_world());
  const uint64_t id = created->create_world().spec().world_id();
  request.mutable_reset()->set_world_id(id);
  ASSERT_TRUE(peer.Call(request)->has_observation());

  zmq::context_t context(1);
  zmq::socket_t sub(context, zmq::socket_type::sub);
  sub.set(zmq::sockopt::linger, 0);
  sub.set(zmq::sockopt::ipv6, true);
  sub.set(zmq::sockopt::subscribe, "world/" + std::to_string(id) + "/");
  sub.connect(server.stream_endpoint());
  request.mutable_step()->set_world_id(id);
  request.mutable_step()->set_action(pong::v1::ACTION_UP);
  bool streamed = false;
  for (int i = 0; i < 200 && !streamed; ++i) {
    ASSERT_TRUE(peer.Call(request)->has_observation());
    zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
    streamed = zmq::poll(&item, 1, std::chrono::milliseconds(20)) > 0;
  }
  EXPECT_TRUE(streamed) << "no streamed frame arrived over tcp://[::1]";
}

TEST(Server, RealTimeWorldAdvancesOnItsOwnClockAndTheLatestActionWins) {
  auto server = StartServer({"--ground-truth"});
  auto client = Connect(server);
  auto spec = client.CreateWorld({}, 9, pong::v1::FRAME_ENCODING_PACKED_BITS, 200);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  const uint64_t id = spec->world_id();
  auto sub = pong::client::StreamSubscriber::Connect(server.stream_endpoint(), id);
  ASSERT_TRUE(sub.ok());
  ASSERT_TRUE(sub->Next(2000).has_value()) << "a real-time world streams frames by itself";
  auto before = client.Step(id, Action::kUp);  // sets the action, returns the latest frame
  ASSERT_TRUE(before.ok());
  const auto truth0 = client.GetGroundTruth(id);
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  auto after = client.Step(id, Action::kUp);
  ASSERT_TRUE(after.ok());
  EXPECT_GT(after->step + 1000 * (after->episode - before->episode), before->step + 5);
  const auto truth1 = client.GetGroundTruth(id);
  ASSERT_TRUE(truth0.ok() && truth1.ok());
  EXPECT_LT(truth1->paddle_y(), truth0->paddle_y()) << "paddles move up under ACTION_UP";
}

TEST(Server, ReapsIdleWorlds) {
  auto server = StartServer({"--idle-timeout", "0.3"});
  auto client = Connect(server);
  const uint64_t id = CreateWorld(client, 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(1600));
  auto reset = client.Reset(id);
  ASSERT_FALSE(reset.ok());
  EXPECT_EQ(reset.status().code(), p2p::StatusCode::kNotFound);
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->worlds_reaped(), 1u);
}

TEST(Server, StepBeforeResetAndAfterTheEndAreRefused) {
  auto server = StartServer();
  auto client = Connect(server);
  pong::v1::WorldConfig short_episodes;
  short_episodes.set_max_steps(3);
  const uint64_t id = CreateWorld(client, 1, short_episodes);
  auto early = client.Step(id, Action::kUp);
  ASSERT_FALSE(early.ok());
  EXPECT_EQ(early.status().code(), p2p::StatusCode::kFailedPrecondition);
  EXPECT_NE(early.status().message().find("Reset"), std::string::npos);
  ASSERT_TRUE(client.Reset(id).ok());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(client.Step(id, Action::kUp).ok());
  auto late = client.Step(id, Action::kUp);
  ASSERT_FALSE(late.ok());
  EXPECT_NE(late.status().message().find("truncated"), std::string::npos);
}

TEST(Server, BytesEncodingCarriesTheSameFrame) {
  auto server = StartServer();
  auto client = Connect(server);
  auto packed = client.CreateWorld({}, 5, pong::v1::FRAME_ENCODING_PACKED_BITS);
  auto bytes = client.CreateWorld({}, 5, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_TRUE(packed.ok() && bytes.ok());
  auto a = client.Reset(packed->world_id());
  auto b = client.Reset(bytes->world_id());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(p2p::BitFrame(a->frame()), p2p::BitFrame(b->frame()));
  EXPECT_EQ(p2p::BitFrame(a->frame()).CountOn(),
            2u * 2 * 300 + 2u * 4 * 30 + 4u * 4);  // walls, paddles, puck
}

TEST(Server, GroundTruthNeedsTheFlag) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t id = CreateWorld(client, 1);
  auto truth = client.GetGroundTruth(id);
  ASSERT_FALSE(truth.ok());
  EXPECT_NE(truth.status().message().find("--ground-truth"), std::string::npos);
}

TEST(Server, ShutsDownCleanlyOnSigterm) {
  auto started = ServerProcess::Start();
  ASSERT_TRUE(started.ok());
  const pid_t pid = started->pid();
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  int status = 0;
  for (int i = 0; i < 300 && waitpid(pid, &status, WNOHANG) == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

// --- Bad input: each gets an error naming the problem, and the server keeps serving. ---

class BadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(StartServer({"--max-message-bytes", "65536"}));
    peer_ = std::make_unique<WirePeer>(server_->endpoint(), 3000);
  }
  // Another client can still do a full round of work.
  void ExpectServerStillServes() {
    ASSERT_TRUE(server_->Alive());
    auto client = Connect(*server_);
    const uint64_t id = CreateWorld(client, 1);
    ASSERT_TRUE(client.Reset(id).ok());
    ASSERT_TRUE(client.Step(id, Action::kUp).ok());
  }
  void ExpectError(const std::optional<pong::v1::Response>& reply, pong::v1::ErrorCode code,
                   const std::string& needle) {
    ASSERT_TRUE(reply.has_value()) << "no reply";
    ASSERT_TRUE(reply->has_error());
    EXPECT_EQ(reply->error().code(), code) << reply->error().message();
    EXPECT_NE(reply->error().message().find(needle), std::string::npos) << reply->error().message();
  }
  std::unique_ptr<ServerProcess> server_;
  // Sends `bytes` as they are (request ids included) and returns the reply.
  std::optional<pong::v1::Response> Ask(const std::string& bytes) {
    peer_->SendBytes(bytes);
    return peer_->Receive();
  }
  std::optional<pong::v1::Response> Ask(const pong::v1::Request& request) {
    return Ask(request.SerializeAsString());
  }
  std::unique_ptr<WirePeer> peer_;
};

TEST_F(BadInput, GarbageBytes) {
  ExpectError(Ask("\xff\xff\xff\xff garbage"), pong::v1::ERROR_CODE_MALFORMED, "parse");
  ExpectServerStillServes();
}

TEST_F(BadInput, TruncatedProtobuf) {
  pong::v1::Request request;
  request.set_request_id(5);
  request.mutable_create_world()->set_seed(123456789);
  request.mutable_create_world()->mutable_config()->set_width(300);
  const std::string bytes = request.SerializeAsString();
  ExpectError(Ask(bytes.substr(0, bytes.size() - 3)), pong::v1::ERROR_CODE_MALFORMED, "truncated");
  ExpectServerStillServes();
}

TEST_F(BadInput, UnknownRequestKind) {
  // Field 99 (a kind from some future version), length-delimited, empty; request_id 7.
  const std::string bytes = std::string("\x08\x07", 2) + std::string("\x9a\x06\x00", 3);
  auto reply = Ask(bytes);
  ExpectError(reply, pong::v1::ERROR_CODE_UNKNOWN_REQUEST, "kind");
  EXPECT_EQ(reply->request_id(), 7u);
  ExpectServerStillServes();
}

TEST_F(BadInput, WrongProtocolVersion) {
  pong::v1::Request request;
  request.set_request_id(3);
  request.mutable_handshake()->set_protocol_version(static_cast<pong::v1::ProtocolVersion>(2));
  auto reply = Ask(request);
  ExpectError(reply, pong::v1::ERROR_CODE_VERSION_MISMATCH, "version 1");
  EXPECT_EQ(reply->request_id(), 3u);
  ExpectServerStillServes();
}

TEST_F(BadInput, UnknownWorldId) {
  pong::v1::Request request;
  request.mutable_reset()->set_world_id(987654);
  ExpectError(Ask(request), pong::v1::ERROR_CODE_NOT_FOUND, "987654");
  ExpectServerStillServes();
}

TEST_F(BadInput, ActionOutOfRange) {
  // The peer steps a world of its own: another client's would be PERMISSION_DENIED.
  pong::v1::Request create;
  create.mutable_create_world()->set_seed(1);
  const auto created = Ask(create);
  ASSERT_TRUE(created.has_value() && created->has_create_world());
  const uint64_t id = created->create_world().spec().world_id();
  pong::v1::Request reset;
  reset.mutable_reset()->set_world_id(id);
  ASSERT_TRUE(Ask(reset)->has_observation());
  pong::v1::Request request;
  request.mutable_step()->set_world_id(id);
  request.mutable_step()->set_action(static_cast<pong::v1::Action>(7));
  ExpectError(Ask(request), pong::v1::ERROR_CODE_INVALID_ARGUMENT, "action 7");
  request.mutable_step()->set_action(pong::v1::ACTION_UNSPECIFIED);
  ExpectError(Ask(request), pong::v1::ERROR_CODE_INVALID_ARGUMENT, "action 0");
  ExpectServerStillServes();
}

TEST_F(BadInput, StepOnAClosedWorld) {
  auto client = Connect(*server_);
  const uint64_t id = CreateWorld(client, 1);
  ASSERT_TRUE(client.Reset(id).ok());
  ASSERT_TRUE(client.CloseWorld(id).ok());
  pong::v1::Request request;
  request.mutable_step()->set_world_id(id);
  request.mutable_step()->set_action(pong::v1::ACTION_UP);
  ExpectError(Ask(request), pong::v1::ERROR_CODE_NOT_FOUND, "closed");
  ExpectServerStillServes();
}

TEST_F(BadInput, MessageOverTheSizeLimit) {
  pong::v1::Request request;
  request.mutable_handshake()->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
  request.mutable_handshake()->set_client_name(std::string(100000, 'x'));
  ExpectError(Ask(request), pong::v1::ERROR_CODE_TOO_LARGE, "65536");
  ExpectServerStillServes();
}

TEST_F(BadInput, InvalidWorldConfigNamesTheField) {
  pong::v1::Request request;
  request.mutable_create_world()->mutable_config()->set_paddle_height(5000);
  ExpectError(Ask(request), pong::v1::ERROR_CODE_INVALID_ARGUMENT, "paddle_height");
  ExpectServerStillServes();
}

// A client sets one field and the error is on another it left at its default: the message
// names both and the rule between them.
TEST_F(BadInput, CrossFieldRulesNameTheFieldsOfTheRule) {
  const auto expect_rule = [&](const std::function<void(pong::v1::WorldConfig&)>& set,
                               const std::string& field, const std::string& rule,
                               const std::string& change) {
    SCOPED_TRACE(rule);
    pong::v1::Request request;
    set(*request.mutable_create_world()->mutable_config());
    const auto reply = Ask(request);
    if (!field.empty())
      ExpectError(reply, pong::v1::ERROR_CODE_INVALID_ARGUMENT, "'" + field + "'");
    ExpectError(reply, pong::v1::ERROR_CODE_INVALID_ARGUMENT, "by the rule " + rule);
    ExpectError(reply, pong::v1::ERROR_CODE_INVALID_ARGUMENT, "change " + change);
  };
  expect_rule([](auto& c) { c.set_paddle_height(1); }, "puck_size",
              "puck_size <= paddle_height (1)", "puck_size or paddle_height");
  expect_rule([](auto& c) { c.set_puck_size(1), c.set_puck_speed_x(4); }, "puck_speed_x",
              "puck_speed_x <= 3 * puck_size (3 * 1)", "puck_speed_x or puck_size");
  expect_rule([](auto& c) { c.set_puck_speed_x(0.25); }, "puck_vy_max",
              "puck_vy_max <= puck_speed_x (0.25)", "puck_vy_max or puck_speed_x");
  expect_rule([](auto& c) { c.set_height(60), c.set_wall_thickness(20); }, "wall_thickness",
              "wall_thickness <= height / 4 (60 / 4)", "wall_thickness or height");
  expect_rule([](auto& c) { c.set_height(40), c.set_wall_thickness(10); }, "paddle_height",
              "paddle_height <= height - 2 * wall_thickness (40 - 2 * 10)",
              "paddle_height, height or wall_thickness");
  expect_rule([](auto& c) { c.set_width(200), c.set_paddle_margin(50), c.set_puck_size(30); }, "",
              "width - 2 * paddle_margin - 2 * paddle_width >= 4 * puck_size",
              "width, paddle_margin, paddle_width or puck_size");
  ExpectServerStillServes();
}

TEST_F(BadInput, MultiFrameMessageIsAnsweredAndCounted) {
  peer_->SendFrames({"a", "b"});
  ExpectError(peer_->Receive(), pong::v1::ERROR_CODE_MALFORMED, "2 frames");
  auto client = Connect(*server_);
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_GE(list->errors(), 1u);
  ExpectServerStillServes();
}

}  // namespace
