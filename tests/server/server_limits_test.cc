// Networked tests of the server's resource limits: the real pong-server binary on free loopback
// ports, driven by the client library and by raw ZeroMQ sockets for requests a client library
// would never send. Each limit must refuse cleanly, name itself, and leave the server serving.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "common/process_stats.h"
#include "pong/client/client.h"
#include "pong/client/observation.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_path.h"
#include "tests/support/test_client.h"
#include "tests/support/wire_peer.h"

namespace {

using pong::client::Client;
using pong::testing::Connect;
using pong::testing::ServerProcess;
using pong::testing::StartServer;
using pong::testing::WirePeer;

void ExpectError(const std::optional<pong::v1::Response>& reply, pong::v1::ErrorCode code,
                 const std::string& needle) {
  ASSERT_TRUE(reply.has_value()) << "no reply";
  ASSERT_TRUE(reply->has_error()) << "expected an error mentioning '" << needle << "'";
  EXPECT_EQ(reply->error().code(), code) << reply->error().message();
  EXPECT_NE(reply->error().message().find(needle), std::string::npos) << reply->error().message();
}

pong::v1::Request CreateRequest(double tick_rate_hz) {
  pong::v1::Request request;
  request.mutable_create_world()->set_seed(1);
  request.mutable_create_world()->set_tick_rate_hz(tick_rate_hz);
  return request;
}

TEST(ServerLimits, TickRatesWhosePeriodDoesNotFitAreRefusedNamingTheField) {
  auto server = StartServer();
  WirePeer peer(server.endpoint());
  for (const double rate :
       {1e-11, 1e-300, std::numeric_limits<double>::denorm_min(), 1e-4, -1.0, 1001.0,
        std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    SCOPED_TRACE(rate);
    pong::v1::Request create = CreateRequest(rate);
    auto reply = peer.Call(create);
    ExpectError(reply, pong::v1::ERROR_CODE_INVALID_ARGUMENT, "tick_rate_hz");
    if (reply && reply->has_error()) {
      EXPECT_NE(reply->error().message().find("[0.001, 1000]"), std::string::npos)
          << "the error gives the accepted range: " << reply->error().message();
    }
  }
  auto client = Connect(server);
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->worlds_size(), 0);
}

TEST(ServerLimits, TheSlowestAcceptedTickRateDoesNotSpin) {
  auto server = StartServer();
  auto client = Connect(server);
  auto spec = client.CreateWorld({}, 1, pong::v1::FRAME_ENCODING_PACKED_BITS, 1e-3);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  // One tick is due at creation; the next only after 1000 s.
  EXPECT_LE(list->steps(), 1u);
}

// A real-time world's server sleeps until each tick: a step costs microseconds, so a 100 Hz
// world (and one at 1,000 Hz) keeps its server's CPU use to a few percent of a core, measured
// from /proc over seconds. (Waits rounded down to whole milliseconds and then polled with a zero
// timeout spun ~9% of a core at 100 Hz and ~100% at 1,000 Hz.)
TEST(ServerLimits, ARealTimeWorldsServerSleepsUntilEachTick) {
  for (const double rate : {100.0, 1000.0}) {
    SCOPED_TRACE(rate);
    auto server = StartServer();
    auto client = Connect(server);
    auto spec = client.CreateWorld({}, 1, pong::v1::FRAME_ENCODING_PACKED_BITS, rate);
    ASSERT_TRUE(spec.ok()) << spec.status().message();
    const auto before = p2p::CpuSeconds(server.pid());
    const uint64_t steps_before = client.ListWorlds()->steps();
    const auto start = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::seconds(3));
    const auto after = p2p::CpuSeconds(server.pid());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const uint64_t steps = client.ListWorlds()->steps() - steps_before;
    ASSERT_TRUE(before && after);
    const double share = (*after - *before) / seconds;
    EXPECT_LT(share, rate < 500 ? 0.03 : 0.15)
        << "the server used " << share * 100 << "% of a core for one " << rate << " Hz world";
    EXPECT_GT(static_cast<double>(steps), 0.5 * rate * seconds) << "the world kept ticking";
  }
}

TEST(ServerLimits, ExtremeConfigIntegersAreRefusedNamingTheField) {
  auto server = StartServer();
  WirePeer peer(server.endpoint());
  using Setter = void (pong::v1::WorldConfig::*)(uint32_t);
  const std::pair<const char*, Setter> fields[] = {
      {"width", &pong::v1::WorldConfig::set_width},
      {"height", &pong::v1::WorldConfig::set_height},
      {"wall_thickness", &pong::v1::WorldConfig::set_wall_thickness},
      {"paddle_width", &pong::v1::WorldConfig::set_paddle_width},
      {"paddle_height", &pong::v1::WorldConfig::set_paddle_height},
      {"paddle_margin", &pong::v1::WorldConfig::set_paddle_margin},
      {"paddle_speed", &pong::v1::WorldConfig::set_paddle_speed},
      {"puck_size", &pong::v1::WorldConfig::set_puck_size},
      {"max_steps", &pong::v1::WorldConfig::set_max_steps},
  };
  for (const auto& [name, set] : fields) {
    for (const uint32_t value :
         {uint32_t{0x7fffffff}, uint32_t{0x80000000}, uint32_t{0xffffffff}, uint32_t{0x40000000}}) {
      SCOPED_TRACE(std::string(name) + " = " + std::to_string(value));
      pong::v1::Request request = CreateRequest(0);
      (request.mutable_create_world()->mutable_config()->*set)(value);
      ExpectError(peer.Call(request), pong::v1::ERROR_CODE_INVALID_ARGUMENT, name);
    }
  }
  auto client = Connect(server);
  EXPECT_TRUE(client.CreateWorld({}, 1).ok()) << "the server still serves";
}

TEST(ServerLimits, HandshakeAdvertisesTheLimits) {
  auto server = StartServer({"--max-pipelined-requests", "77", "--max-queued-bytes", "1000000",
                             "--max-frame-pixels", "250000", "--max-world-memory", "5000000"});
  auto client = Connect(server);
  const auto& info = client.server_info();
  EXPECT_EQ(info.max_pipelined_requests(), 77u);
  EXPECT_EQ(info.max_queued_bytes(), 1000000u);
  EXPECT_EQ(info.max_frame_pixels(), 250000u);
  EXPECT_EQ(info.max_world_memory_bytes(), 5000000u);
}

TEST(ServerLimits, DeepPipeliningGetsOneAnswerPerRequestInOrder) {
  auto server = StartServer({"--max-pipelined-requests", "100"});
  WirePeer peer(server.endpoint());
  pong::v1::Request create = CreateRequest(0);
  create.mutable_create_world()->set_encoding(pong::v1::FRAME_ENCODING_BYTES);
  auto created = peer.Call(create);
  ASSERT_TRUE(created && created->has_create_world());
  const uint64_t id = created->create_world().spec().world_id();
  // 5,000 resets sent before a single reply is read: their 60 kB observations fill ZeroMQ's
  // queues and the socket buffers, then the server's own queue for this client.
  constexpr uint64_t kRequests = 5000;
  for (uint64_t i = 1; i <= kRequests; ++i) {
    pong::v1::Request reset;
    reset.set_request_id(i);
    reset.mutable_reset()->set_world_id(id);
    peer.SendBytes(reset.SerializeAsString());
  }
  // Small requests all fit the socket buffers at once, so wait until the server has handled
  // every one before reading: counted requests = CreateWorld, the 5,000, the observer's
  // handshake and its ListWorlds calls so far (each counts itself).
  auto observer = Connect(server);
  uint64_t lists = 0;
  for (const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
       std::chrono::steady_clock::now() < deadline;) {
    auto list = observer.ListWorlds();
    ASSERT_TRUE(list.ok()) << list.status().message();
    if (list->requests() >= 1 + kRequests + 1 + ++lists) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  uint64_t answered = 0;
  uint64_t refused = 0;
  while (auto reply = peer.Receive()) {
    ++answered;
    ASSERT_EQ(reply->request_id(), answered) << "answers come in request order";
    if (reply->has_error()) {
      EXPECT_EQ(reply->error().code(), pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED);
      EXPECT_NE(reply->error().message().find("max_pipelined_requests"), std::string::npos)
          << reply->error().message();
      ++refused;
    } else {
      EXPECT_TRUE(reply->has_observation());
    }
    if (answered == kRequests) break;
  }
  EXPECT_EQ(answered, kRequests) << "every pipelined request gets an answer";
  EXPECT_GT(refused, 0u) << "this test must overflow the server's queue";
  auto list = observer.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->pipelining_rejected(), refused);
  EXPECT_EQ(list->dropped(), 0u);
}

TEST(ServerLimits, FramesOverTheMaximumAreRefusedNamingTheLimit) {
  auto server = StartServer();
  auto client = Connect(server);
  pong::v1::WorldConfig config;
  config.set_width(4096);
  config.set_height(4096);
  auto spec = client.CreateWorld(config, 1, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_FALSE(spec.ok());
  EXPECT_EQ(spec.status().code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_NE(spec.status().message().find("max_frame_pixels"), std::string::npos)
      << spec.status().message();
  config.set_width(1024);
  config.set_height(1024);
  EXPECT_TRUE(client.CreateWorld(config, 1, pong::v1::FRAME_ENCODING_BYTES).ok())
      << "the largest default frame is accepted";
}

TEST(ServerLimits, WorldMemoryBudgetRefusesTheWorldThatWouldExceedIt) {
  auto server = StartServer({"--max-world-memory", "3000000"});
  auto client = Connect(server);
  pong::v1::WorldConfig config;
  config.set_width(1000);
  config.set_height(1000);
  // About 2.25 MB each in FRAME_ENCODING_BYTES: one fits, the second does not.
  auto first = client.CreateWorld(config, 1, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_TRUE(first.ok()) << first.status().message();
  auto second = client.CreateWorld(config, 2, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), p2p::StatusCode::kResourceExhausted);
  EXPECT_NE(second.status().message().find("--max-world-memory"), std::string::npos)
      << second.status().message();
  EXPECT_TRUE(client.CreateWorld(config, 3, pong::v1::FRAME_ENCODING_PACKED_BITS).ok())
      << "packed frames take an eighth of the memory";
  ASSERT_TRUE(client.CloseWorld(first->world_id()).ok());
  EXPECT_TRUE(client.CreateWorld(config, 4, pong::v1::FRAME_ENCODING_BYTES).ok())
      << "closing a world returns its memory";
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_GT(list->world_memory_bytes(), 2000000u);
  EXPECT_LE(list->world_memory_bytes(), 3000000u);
}

TEST(ServerLimits, ASubscriberThatNeverReadsHoldsBoundedMemory) {
  auto server = StartServer({"--max-queued-bytes", "8000000"});
  auto client = Connect(server);
  pong::v1::WorldConfig config;
  config.set_width(1024);
  config.set_height(1024);
  config.set_max_steps(1000000);
  auto spec = client.CreateWorld(config, 1, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  const uint64_t id = spec->world_id();
  zmq::context_t context(1);
  zmq::socket_t subscriber(context, zmq::socket_type::sub);
  subscriber.set(zmq::sockopt::linger, 0);
  subscriber.set(zmq::sockopt::rcvhwm, 1);
  subscriber.set(zmq::sockopt::rcvbuf, 4096);
  subscriber.set(zmq::sockopt::subscribe, spec->stream_topic());
  subscriber.connect(server.stream_endpoint());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the subscription arrives
  ASSERT_TRUE(client.Reset(id).ok());
  const uint64_t before = p2p::ResidentBytes(server.pid()).value_or(0);
  ASSERT_GT(before, 0u);
  // 300 frames of 1 MiB streamed to a subscriber that reads none: unbounded, they would take
  // 300 MB of the server's memory.
  for (int i = 0; i < 300; ++i) {
    pong::client::Observation obs;
    auto stepped = client.Step(id, pong::client::Action::kSteady, obs);
    ASSERT_TRUE(stepped.ok()) << stepped.message();
    if (obs.episode_over()) {
      ASSERT_TRUE(client.Reset(id).ok());
    }
  }
  const uint64_t after = p2p::ResidentBytes(server.pid()).value_or(0);
  EXPECT_LT(after, before + 64'000'000)
      << "resident memory grew from " << before << " to " << after << " bytes";
}

TEST(ServerLimits, ProtobufDiagnosticsFollowTheLogLevel) {
  const std::string log = pong::testing::UniqueTempPath("pong-server.stderr").string();
  {
    auto server = StartServer({"--log-level", "error"}, log);
    WirePeer peer(server.endpoint());
    pong::v1::Request request;
    request.set_request_id(9);
    request.mutable_handshake()->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
    // A string field holding bytes that are not UTF-8 (this process's protobuf may warn).
    request.mutable_handshake()->set_client_name("\xff\xfe");
    peer.SendBytes(request.SerializeAsString());
    auto reply = peer.Receive();
    ASSERT_TRUE(reply.has_value()) << "the server answers the request";
    ASSERT_TRUE(reply->has_error()) << "a string field must hold UTF-8";
    EXPECT_EQ(reply->error().code(), pong::v1::ERROR_CODE_MALFORMED);
  }
  std::ifstream in(log);
  const std::string stderr_text((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  EXPECT_EQ(stderr_text, "") << "nothing below --log-level error reaches stderr";
  std::filesystem::remove(log);
}

}  // namespace
