// Networked tests of the bound on replies a client does not read: the real pong-server binary,
// driven by raw DEALER sockets that take (almost) nothing off the connection, so that every
// reply stays in the server, in its own queue or in ZeroMQ's send queue. The server's resident
// memory (/proc/PID/status VmRSS) must stay within what docs/SECURITY.md states, and once the
// client reads, every request has its answer, in request order. The suites run at 1 and at 2
// threads (PONG_SERVER_THREADS): with 2, a client's second world lands on another shard than
// its first, so its requests are served by a shard thread, beside the transport's.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "common/process_stats.h"
#include "pong/v1/pong.pb.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"

namespace {

using pong::testing::Connect;
using pong::testing::ServerProcess;
using pong::testing::StartServer;

// A connection that reads nothing until asked: ZeroMQ's receive queue of one message and a
// small kernel buffer, so the server's replies wait on the server's side. The buffer holds one
// loopback segment (64 KiB): with 4 KiB, a reply was seen to wait over 20 s once the client
// read after a long wait (for TCP's zero-window probe, whose interval grows meanwhile).
class SilentPeer {
 public:
  SilentPeer(zmq::context_t& context, const std::string& endpoint)
      : socket_(context, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.set(zmq::sockopt::rcvhwm, 1);
    socket_.set(zmq::sockopt::rcvbuf, 64 * 1024);
    socket_.set(zmq::sockopt::rcvtimeo, 20000);
    socket_.connect(endpoint);
  }
  void Send(const pong::v1::Request& request) {
    const std::string bytes = request.SerializeAsString();
    socket_.send(zmq::buffer(bytes), zmq::send_flags::none);
  }
  std::optional<pong::v1::Response> Receive() {
    zmq::message_t message;
    if (!socket_.recv(message)) return std::nullopt;
    pong::v1::Response response;
    if (!response.ParseFromArray(message.data(), static_cast<int>(message.size()))) {
      return std::nullopt;
    }
    return response;
  }

 private:
  zmq::socket_t socket_;
};

// Creates a world of `width` x `height` in `encoding` over `peer` (request id 1); its id.
uint64_t CreateWorld(SilentPeer& peer, int width, int height, pong::v1::FrameEncoding encoding) {
  pong::v1::Request create;
  create.set_request_id(1);
  create.mutable_create_world()->set_seed(7);
  create.mutable_create_world()->set_encoding(encoding);
  create.mutable_create_world()->mutable_config()->set_width(width);
  create.mutable_create_world()->mutable_config()->set_height(height);
  create.mutable_create_world()->mutable_config()->set_max_steps(1000000);
  peer.Send(create);
  auto created = peer.Receive();
  EXPECT_TRUE(created && created->has_create_world())
      << (created && created->has_error() ? created->error().message() : "no reply");
  return created && created->has_create_world() ? created->create_world().spec().world_id() : 0;
}

// What a pipelined request does to its world(s).
enum class Kind { kResets, kSteps, kBatches };

const char* Name(Kind kind) {
  switch (kind) {
    case Kind::kResets:
      return "resets";
    case Kind::kSteps:
      return "steps";
    case Kind::kBatches:
      return "batches";
  }
  return "?";
}

// Sends `count` requests with ids 2, 3, ..., taking the worlds `ids` in turn: Resets, Steps,
// or Batches of one Step on each of the worlds.
void Pipeline(SilentPeer& peer, const std::vector<uint64_t>& ids, int count, Kind kind) {
  for (int i = 0; i < count; ++i) {
    pong::v1::Request request;
    request.set_request_id(static_cast<uint64_t>(i) + 2);
    const uint64_t id = ids[static_cast<size_t>(i) % ids.size()];
    switch (kind) {
      case Kind::kResets:
        request.mutable_reset()->set_world_id(id);
        break;
      case Kind::kSteps:
        request.mutable_step()->set_world_id(id);
        request.mutable_step()->set_action(pong::v1::ACTION_STEADY);
        break;
      case Kind::kBatches:
        for (const uint64_t each : ids) {
          auto* step = request.mutable_batch()->add_items()->mutable_step();
          step->set_world_id(each);
          step->set_action(pong::v1::ACTION_STEADY);
        }
        break;
    }
    peer.Send(request);
  }
}

// Resets world `id` over `peer` (request id 1), so that it takes Steps.
void ResetOnce(SilentPeer& peer, uint64_t id) {
  pong::v1::Request reset;
  reset.set_request_id(1);
  reset.mutable_reset()->set_world_id(id);
  peer.Send(reset);
  auto reply = peer.Receive();
  EXPECT_TRUE(reply && reply->has_observation())
      << (reply && reply->has_error() ? reply->error().message() : "no reply");
}

// Waits until the server has counted `requests` requests besides the observer's own.
void WaitHandled(const ServerProcess& server, uint64_t requests) {
  auto observer = Connect(server.endpoint());
  uint64_t own = 1;  // its handshake
  for (const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
       std::chrono::steady_clock::now() < deadline;) {
    auto list = observer.ListWorlds();
    ASSERT_TRUE(list.ok()) << list.status().message();
    if (list->requests() >= requests + ++own) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  FAIL() << "the server did not handle the " << requests << " requests in time";
}

// Reads `count` answers of ids 2, 3, ... in order; the observations among them.
int ReadInOrder(SilentPeer& peer, int count) {
  int observations = 0;
  for (int i = 0; i < count; ++i) {
    auto reply = peer.Receive();
    EXPECT_TRUE(reply.has_value()) << "answer " << i << " of " << count << " is missing";
    if (!reply) return observations;
    EXPECT_EQ(reply->request_id(), static_cast<uint64_t>(i) + 2) << "answers come in order";
    if (reply->has_observation() || reply->has_batch()) {
      ++observations;
    } else {
      EXPECT_TRUE(reply->has_error());
      // Refused over the limits; or a Step after the episode ended.
      EXPECT_TRUE(reply->error().code() == pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED ||
                  reply->error().code() == pong::v1::ERROR_CODE_FAILED_PRECONDITION)
          << reply->error().message();
    }
  }
  return observations;
}

constexpr uint64_t kMiB = 1 << 20;
// Replies of 1 MiB that a loopback connection's socket buffers take on their way to a client
// that does not read, at most.
constexpr uint64_t kKernelReplies = 8;

// The hostile case: one connection, one 1024 x 1024 world of BYTES frames, 2,000 Resets, nothing
// read. Unbounded, ZeroMQ's send queue alone would hold 1,000 replies of 1 MiB. The world is
// the client's second (its first is small), so with threads > 1 a shard thread serves it.
TEST(UnreadReplies, AClientThatNeverReadsHoldsBoundedMemory) {
  constexpr uint64_t kQueued = 16 * kMiB;
  auto server = StartServer({"--max-queued-bytes", std::to_string(kQueued)});
  zmq::context_t context(1);
  SilentPeer peer(context, server.endpoint());
  ASSERT_NE(CreateWorld(peer, 64, 64, pong::v1::FRAME_ENCODING_PACKED_BITS), 0u);
  const uint64_t id = CreateWorld(peer, 1024, 1024, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_NE(id, 0u);
  ResetOnce(peer, id);  // the world's own frames are in memory before
  const uint64_t before = p2p::ResidentBytes(server.pid()).value_or(0);
  ASSERT_GT(before, 0u);
  constexpr int kResets = 2000;
  Pipeline(peer, {id}, kResets, Kind::kResets);
  WaitHandled(server, 3 + kResets);
  const uint64_t held = p2p::ResidentBytes(server.pid()).value_or(0);
  RecordProperty("resident_before_bytes", std::to_string(before));
  RecordProperty("resident_held_bytes", std::to_string(held));
  // docs/SECURITY.md: max_queued_bytes of replies, one more reply, and as many bytes of
  // refusals; 8 MiB for the allocator's slack.
  EXPECT_LT(held, before + 2 * kQueued + 9 * kMiB)
      << "resident memory grew from " << before << " to " << held << " bytes";
  const int observations = ReadInOrder(peer, kResets);
  EXPECT_GE(observations, 1);
  // Besides the bound, the kernel's socket buffers of the connection (no memory of the server)
  // take a few replies.
  EXPECT_LE(static_cast<uint64_t>(observations), kQueued / kMiB + kKernelReplies)
      << "no more replies were made than the bound holds";
}

// The same with a 4096 x 4096 world, whose BYTES replies take 16 MiB: 100 Resets, unbounded,
// would hold 1.6 GB.
TEST(UnreadReplies, AClientWithAVeryLargeWorldHoldsBoundedMemory) {
  constexpr uint64_t kQueued = 64 * kMiB;  // the default
  constexpr uint64_t kReply = 16 * kMiB;
  auto server = StartServer({"--max-frame-pixels", std::to_string(4096 * 4096)});
  zmq::context_t context(1);
  SilentPeer peer(context, server.endpoint());
  ASSERT_NE(CreateWorld(peer, 64, 64, pong::v1::FRAME_ENCODING_PACKED_BITS), 0u);
  const uint64_t id = CreateWorld(peer, 4096, 4096, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_NE(id, 0u);
  ResetOnce(peer, id);
  const uint64_t before = p2p::ResidentBytes(server.pid()).value_or(0);
  constexpr int kResets = 100;
  Pipeline(peer, {id}, kResets, Kind::kResets);
  WaitHandled(server, 3 + kResets);
  const uint64_t held = p2p::ResidentBytes(server.pid()).value_or(0);
  RecordProperty("resident_before_bytes", std::to_string(before));
  RecordProperty("resident_held_bytes", std::to_string(held));
  EXPECT_LT(held, before + 2 * kQueued + kReply + 8 * kMiB)
      << "resident memory grew from " << before << " to " << held << " bytes";
  const int observations = ReadInOrder(peer, kResets);
  EXPECT_GE(observations, 1);
  EXPECT_LE(static_cast<uint64_t>(observations), kQueued / kReply + 2)
      << "no more replies were made than the bound holds (and the socket buffers take)";
}

// The hostile clients at the server's default limits (64 MiB per client, 256 MiB in all): one
// and two connections, each with a 1024 x 1024 world sending 2,000 Resets or a 4096 x 4096
// world sending 100, in BYTES, reading nothing. Each world is its client's second, so with
// threads > 1 a shard thread serves it. The resident memory before and held is recorded.
TEST(UnreadReplies, HostileClientsAtTheDefaultLimitsHoldBoundedMemory) {
  constexpr uint64_t kQueued = 64 * kMiB;
  struct Scenario {
    int side;
    int resets;
  };
  for (const Scenario scenario : {Scenario{1024, 2000}, Scenario{4096, 100}}) {
    const uint64_t reply = static_cast<uint64_t>(scenario.side) * scenario.side;
    for (const int connections : {1, 2}) {
      const std::string name =
          fmt::format("{}x{}_{}conn", scenario.side, scenario.side, connections);
      SCOPED_TRACE(name);
      auto server = StartServer({"--max-frame-pixels", std::to_string(reply)});
      zmq::context_t context(1);
      std::vector<std::unique_ptr<SilentPeer>> peers;
      std::vector<uint64_t> ids;
      for (int i = 0; i < connections; ++i) {
        peers.push_back(std::make_unique<SilentPeer>(context, server.endpoint()));
        ASSERT_NE(CreateWorld(*peers.back(), 64, 64, pong::v1::FRAME_ENCODING_PACKED_BITS), 0u);
        ids.push_back(CreateWorld(*peers.back(), scenario.side, scenario.side,
                                  pong::v1::FRAME_ENCODING_BYTES));
        ASSERT_NE(ids.back(), 0u);
        ResetOnce(*peers.back(), ids.back());
      }
      const uint64_t before = p2p::ResidentBytes(server.pid()).value_or(0);
      for (int i = 0; i < connections; ++i) {
        Pipeline(*peers[static_cast<size_t>(i)], {ids[static_cast<size_t>(i)]}, scenario.resets,
                 Kind::kResets);
      }
      WaitHandled(server, static_cast<uint64_t>(connections) * (3 + scenario.resets));
      const uint64_t held = p2p::ResidentBytes(server.pid()).value_or(0);
      RecordProperty(name + "_before_bytes", std::to_string(before));
      RecordProperty(name + "_held_bytes", std::to_string(held));
      // docs/SECURITY.md: per client max_queued_bytes and one reply, and as many bytes of
      // refusals (the server-wide 256 MiB is not reached); 8 MiB for the allocator's slack.
      EXPECT_LT(held, before + connections * (2 * kQueued + reply) + 8 * kMiB)
          << "resident memory grew from " << before << " to " << held << " bytes";
      int observations = 0;
      for (auto& peer : peers) observations += ReadInOrder(*peer, scenario.resets);
      EXPECT_LE(static_cast<uint64_t>(observations),
                connections * (kQueued / reply + 1 + kKernelReplies * kMiB / reply + 1))
          << "no more replies were made than the bound holds (and the socket buffers take)";
    }
  }
}

// The bound refuses no more than the replies need: 1,000 Resets of the default 300 x 200 world
// in BYTES (60 kB each, 60 MB in all) fit the default 64 MiB, at their largest too, so every
// one is served, whether the transport's thread or a shard thread serves the world.
TEST(UnreadReplies, ADeepPipelineWithinTheLimitsIsServedWhole) {
  auto server = StartServer();
  zmq::context_t context(1);
  SilentPeer peer(context, server.endpoint());
  ASSERT_NE(CreateWorld(peer, 64, 64, pong::v1::FRAME_ENCODING_PACKED_BITS), 0u);
  const uint64_t id = CreateWorld(peer, 300, 200, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_NE(id, 0u);
  constexpr int kResets = 1000;
  Pipeline(peer, {id}, kResets, Kind::kResets);
  WaitHandled(server, 2 + kResets);
  EXPECT_EQ(ReadInOrder(peer, kResets), kResets) << "no request was refused";
}

// Several connections together: the server-wide bound refuses what one client's would allow.
TEST(UnreadReplies, AllClientsTogetherAreBoundedByTheServerWideLimit) {
  constexpr uint64_t kQueued = 16 * kMiB;
  constexpr uint64_t kTotal = 24 * kMiB;
  auto server = StartServer({"--max-queued-bytes", std::to_string(kQueued),
                             "--max-total-queued-bytes", std::to_string(kTotal)});
  zmq::context_t context(1);
  std::vector<std::unique_ptr<SilentPeer>> peers;
  std::vector<uint64_t> ids;
  for (int i = 0; i < 3; ++i) {
    peers.push_back(std::make_unique<SilentPeer>(context, server.endpoint()));
    ids.push_back(CreateWorld(*peers.back(), 1024, 1024, pong::v1::FRAME_ENCODING_BYTES));
    ASSERT_NE(ids.back(), 0u);
  }
  const uint64_t before = p2p::ResidentBytes(server.pid()).value_or(0);
  constexpr int kResets = 200;
  for (size_t i = 0; i < peers.size(); ++i) Pipeline(*peers[i], {ids[i]}, kResets, Kind::kResets);
  WaitHandled(server, uint64_t{3} * (1 + kResets));
  const uint64_t held = p2p::ResidentBytes(server.pid()).value_or(0);
  EXPECT_LT(held, before + 2 * kTotal + 3 * kMiB + 8 * kMiB)
      << "resident memory grew from " << before << " to " << held << " bytes";
  int observations = 0;
  for (auto& peer : peers) observations += ReadInOrder(*peer, kResets);
  EXPECT_LE(static_cast<uint64_t>(observations), kTotal / kMiB + 3 * kKernelReplies)
      << "the server-wide limit bounds the replies of all clients";
}

// A property test: world sizes, encodings, worlds per connection (with threads > 1 a second
// world is on another shard), pipelining depths, Resets, Steps or Batches, and connections,
// drawn from a fixed seed for a bounded number of cases, each against a fresh server. In each,
// the resident memory stays within the bound and every answer arrives in order.
TEST(UnreadReplies, TheBoundHoldsForAnyMixOfWorldsEncodingsDepthsAndConnections) {
  constexpr uint64_t kQueued = 8 * kMiB;
  constexpr uint64_t kTotal = 12 * kMiB;
  constexpr int kCases = 6;
  const int sizes[][2] = {{300, 200}, {512, 512}, {1024, 512}, {1024, 1024}};
  const pong::v1::FrameEncoding encodings[] = {pong::v1::FRAME_ENCODING_BYTES,
                                               pong::v1::FRAME_ENCODING_PACKED_BITS,
                                               pong::v1::FRAME_ENCODING_ROW_RUNS};
  const Kind kinds[] = {Kind::kResets, Kind::kSteps, Kind::kBatches};
  std::mt19937_64 rng(20261224);
  for (int c = 0; c < kCases; ++c) {
    const auto pick = [&rng](size_t n) { return static_cast<size_t>(rng() % n); };
    const int connections = 1 + static_cast<int>(pick(3));
    const int depth = 1 + static_cast<int>(pick(1500));
    const Kind kind = kinds[pick(std::size(kinds))];
    SCOPED_TRACE(
        fmt::format("case {}: {} connection(s), depth {}, {}", c, connections, depth, Name(kind)));
    auto server = StartServer({"--max-queued-bytes", std::to_string(kQueued),
                               "--max-total-queued-bytes", std::to_string(kTotal)});
    zmq::context_t context(1);
    std::vector<std::unique_ptr<SilentPeer>> peers;
    std::vector<std::vector<uint64_t>> ids(static_cast<size_t>(connections));
    uint64_t requests = 0;
    uint64_t largest = 0;  // pixels of the largest reply's frames
    for (auto& worlds : ids) {
      peers.push_back(std::make_unique<SilentPeer>(context, server.endpoint()));
      const size_t count = 1 + pick(2);
      uint64_t pixels = 0;
      for (size_t w = 0; w < count; ++w) {
        const auto* size = sizes[pick(std::size(sizes))];
        const auto encoding = encodings[pick(std::size(encodings))];
        const auto area = static_cast<uint64_t>(size[0]) * static_cast<uint64_t>(size[1]);
        pixels = kind == Kind::kBatches ? pixels + area : std::max(pixels, area);
        worlds.push_back(CreateWorld(*peers.back(), size[0], size[1], encoding));
        ASSERT_NE(worlds.back(), 0u);
        ++requests;
        if (kind != Kind::kResets) {  // a Step needs a Reset first
          ResetOnce(*peers.back(), worlds.back());
          ++requests;
        }
      }
      largest = std::max(largest, pixels);
    }
    const uint64_t before = p2p::ResidentBytes(server.pid()).value_or(0);
    for (size_t i = 0; i < peers.size(); ++i) Pipeline(*peers[i], ids[i], depth, kind);
    WaitHandled(server, requests + static_cast<uint64_t>(connections * depth));
    const uint64_t held = p2p::ResidentBytes(server.pid()).value_or(0);
    EXPECT_LT(held, before + 2 * kTotal + connections * (largest + kMiB) + 8 * kMiB)
        << "resident memory grew from " << before << " to " << held << " bytes";
    for (auto& peer : peers) ReadInOrder(*peer, depth);
  }
}

}  // namespace
