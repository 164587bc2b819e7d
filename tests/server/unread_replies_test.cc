// Networked tests of the bound on replies a client does not read: the real pong-server binary,
// driven by raw DEALER sockets that take (almost) nothing off the connection, so that every
// reply stays in the server, in its own queue or in ZeroMQ's send queue. The server's resident
// memory (/proc/PID/status VmRSS) must stay within what docs/SECURITY.md states, and once the
// client reads, every request has its answer, in request order. The servers run one thread:
// with more, the replies of requests admitted to the shard threads are bounded by
// --max-pipelined-requests, not yet by bytes (docs/SECURITY.md, "Unread replies").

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
// small kernel buffer, so the server's replies wait on the server's side.
class SilentPeer {
 public:
  SilentPeer(zmq::context_t& context, const std::string& endpoint)
      : socket_(context, zmq::socket_type::dealer) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.set(zmq::sockopt::rcvhwm, 1);
    socket_.set(zmq::sockopt::rcvbuf, 4096);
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

// Sends `count` requests on world `id` with ids 2, 3, ...: Resets, or Steps when `steps`.
void Pipeline(SilentPeer& peer, uint64_t id, int count, bool steps) {
  for (int i = 0; i < count; ++i) {
    pong::v1::Request request;
    request.set_request_id(static_cast<uint64_t>(i) + 2);
    if (steps) {
      request.mutable_step()->set_world_id(id);
      request.mutable_step()->set_action(pong::v1::ACTION_STEADY);
    } else {
      request.mutable_reset()->set_world_id(id);
    }
    peer.Send(request);
  }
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
    if (reply->has_observation()) {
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
// read. Unbounded, ZeroMQ's send queue alone would hold 1,000 replies of 1 MiB.
TEST(UnreadReplies, AClientThatNeverReadsHoldsBoundedMemory) {
  constexpr uint64_t kQueued = 16 * kMiB;
  auto server = StartServer({"--threads", "1", "--max-queued-bytes", std::to_string(kQueued)});
  zmq::context_t context(1);
  SilentPeer peer(context, server.endpoint());
  const uint64_t id = CreateWorld(peer, 1024, 1024, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_NE(id, 0u);
  const uint64_t before = p2p::ResidentBytes(server.pid()).value_or(0);
  ASSERT_GT(before, 0u);
  constexpr int kResets = 2000;
  Pipeline(peer, id, kResets, /*steps=*/false);
  WaitHandled(server, 1 + kResets);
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

// Several connections together: the server-wide bound refuses what one client's would allow.
TEST(UnreadReplies, AllClientsTogetherAreBoundedByTheServerWideLimit) {
  constexpr uint64_t kQueued = 16 * kMiB;
  constexpr uint64_t kTotal = 24 * kMiB;
  auto server = StartServer({"--threads", "1", "--max-queued-bytes", std::to_string(kQueued),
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
  for (size_t i = 0; i < peers.size(); ++i) Pipeline(*peers[i], ids[i], kResets, false);
  WaitHandled(server, uint64_t{3} * (1 + kResets));
  const uint64_t held = p2p::ResidentBytes(server.pid()).value_or(0);
  EXPECT_LT(held, before + 2 * kTotal + 3 * kMiB + 8 * kMiB)
      << "resident memory grew from " << before << " to " << held << " bytes";
  int observations = 0;
  for (auto& peer : peers) observations += ReadInOrder(*peer, kResets);
  EXPECT_LE(static_cast<uint64_t>(observations), kTotal / kMiB + 3 * kKernelReplies)
      << "the server-wide limit bounds the replies of all clients";
}

// A property test: world sizes, encodings, pipelining depths, Resets or Steps and connections,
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
  std::mt19937_64 rng(20261224);
  for (int c = 0; c < kCases; ++c) {
    const auto pick = [&rng](size_t n) { return static_cast<size_t>(rng() % n); };
    const int connections = 1 + static_cast<int>(pick(3));
    const int depth = 1 + static_cast<int>(pick(1500));
    const bool steps = pick(2) == 1;
    SCOPED_TRACE(fmt::format("case {}: {} connection(s), depth {}, {}", c, connections, depth,
                             steps ? "steps" : "resets"));
    auto server = StartServer({"--threads", "1", "--max-queued-bytes", std::to_string(kQueued),
                               "--max-total-queued-bytes", std::to_string(kTotal)});
    zmq::context_t context(1);
    std::vector<std::unique_ptr<SilentPeer>> peers;
    std::vector<uint64_t> ids;
    uint64_t largest = 0;
    for (int i = 0; i < connections; ++i) {
      const auto* size = sizes[pick(std::size(sizes))];
      const auto encoding = encodings[pick(std::size(encodings))];
      largest = std::max<uint64_t>(largest, static_cast<uint64_t>(size[0]) * size[1]);
      peers.push_back(std::make_unique<SilentPeer>(context, server.endpoint()));
      ids.push_back(CreateWorld(*peers.back(), size[0], size[1], encoding));
      ASSERT_NE(ids.back(), 0u);
      if (steps) {  // a Step needs a Reset first
        pong::v1::Request reset;
        reset.set_request_id(1);
        reset.mutable_reset()->set_world_id(ids.back());
        peers.back()->Send(reset);
        ASSERT_TRUE(peers.back()->Receive().has_value());
      }
    }
    const uint64_t before = p2p::ResidentBytes(server.pid()).value_or(0);
    for (int i = 0; i < connections; ++i) Pipeline(*peers[i], ids[i], depth, steps);
    WaitHandled(server, static_cast<uint64_t>(connections) * (1 + depth + (steps ? 1 : 0)));
    const uint64_t held = p2p::ResidentBytes(server.pid()).value_or(0);
    EXPECT_LT(held, before + 2 * kTotal + connections * (largest + kMiB) + 8 * kMiB)
        << "resident memory grew from " << before << " to " << held << " bytes";
    for (auto& peer : peers) ReadInOrder(*peer, depth);
  }
}

}  // namespace
