// Tests of the C++ client library: frame decoding, server errors as statuses, timeouts and the
// Lazy Pirate rule over tcp. A real pong-server binary answers wherever a well-behaved server
// is needed; a scripted ROUTER socket stands in where the test needs a server that answers
// late. The typed calls' errors, ownership, pipelining and batches over both of the client's
// transports are in transport_test.cc.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <deque>
#include <string>
#include <thread>
#include <utility>
#include <vector>
#include <zmq.hpp>

#include "pong/client/client.h"
#include "pong/client/frame_decoding.h"
#include "pong/client/observation.h"
#include "pong/client/server_error.h"
#include "pong/common/bit_frame.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"

namespace {

using pong::client::Action;
using pong::client::Client;
using pong::client::Observation;
using pong::testing::Connect;
using pong::testing::ServerProcess;
using pong::testing::StartServer;
using std::chrono::milliseconds;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

// A 37 x 9 frame with an irregular pattern: 333 pixels, 42 packed bytes (the last one padded),
// too many for a string's inline buffer, as real frames are.
p2p::BitFrame Pattern() {
  p2p::BitFrame frame(37, 9);
  for (int y = 0; y < frame.height(); ++y) {
    for (int x = 0; x < frame.width(); ++x) frame.Set(x, y, (x * 7 + y * 3) % 5 < 2);
  }
  return frame;
}

// The packed bytes of Pattern(), as a string.
std::string PatternBytes() {
  const p2p::BitFrame frame = Pattern();
  return std::string(frame.bytes().begin(), frame.bytes().end());
}

pong::v1::Frame Packed(const p2p::BitFrame& frame) {
  pong::v1::Frame wire;
  wire.set_width(static_cast<uint32_t>(frame.width()));
  wire.set_height(static_cast<uint32_t>(frame.height()));
  wire.set_encoding(pong::v1::FRAME_ENCODING_PACKED_BITS);
  wire.set_data(reinterpret_cast<const char*>(frame.bytes().data()), frame.bytes().size());
  return wire;
}

pong::v1::Frame Bytes(const p2p::BitFrame& frame) {
  pong::v1::Frame wire;
  wire.set_width(static_cast<uint32_t>(frame.width()));
  wire.set_height(static_cast<uint32_t>(frame.height()));
  wire.set_encoding(pong::v1::FRAME_ENCODING_BYTES);
  for (int y = 0; y < frame.height(); ++y) {
    for (int x = 0; x < frame.width(); ++x) wire.mutable_data()->push_back(frame.Get(x, y) ? 1 : 0);
  }
  return wire;
}

TEST(DecodeFrame, PackedBits) {
  p2p::BitFrame out;
  ASSERT_TRUE(pong::client::DecodeFrame(Packed(Pattern()), out).ok());
  EXPECT_EQ(out, Pattern());
}

TEST(DecodeFrame, UnspecifiedMeansPackedBits) {
  pong::v1::Frame wire = Packed(Pattern());
  wire.set_encoding(pong::v1::FRAME_ENCODING_UNSPECIFIED);
  p2p::BitFrame out;
  ASSERT_TRUE(pong::client::DecodeFrame(wire, out).ok());
  EXPECT_EQ(out, Pattern());
}

TEST(DecodeFrame, BytesArePacked) {
  p2p::BitFrame out(2, 2);
  out.Set(1, 1, true);
  ASSERT_TRUE(pong::client::DecodeFrame(Bytes(Pattern()), out).ok());
  EXPECT_EQ(out, Pattern());
}

TEST(DecodeFrame, DataOfTheWrongSize) {
  const p2p::BitFrame before(2, 2);
  p2p::BitFrame out = before;
  pong::v1::Frame packed = Packed(Pattern());
  packed.mutable_data()->pop_back();
  auto s = pong::client::DecodeFrame(packed, out);
  EXPECT_EQ(s.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("41 bytes"));
  EXPECT_THAT(s.message(), HasSubstr("37 x 9"));
  pong::v1::Frame bytes = Bytes(Pattern());
  bytes.mutable_data()->push_back(0);
  s = pong::client::DecodeFrame(bytes, out);
  EXPECT_EQ(s.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("FRAME_ENCODING_BYTES"));
  EXPECT_EQ(out, before);
}

TEST(DecodeFrame, BadDimensions) {
  p2p::BitFrame out;
  for (auto [w, h] : {std::pair{0u, 9u}, {37u, 0u}, {20000u, 1u}, {1u, 1u << 31}}) {
    pong::v1::Frame wire = Packed(Pattern());
    wire.set_width(w);
    wire.set_height(h);
    const auto s = pong::client::DecodeFrame(wire, out);
    EXPECT_EQ(s.code(), p2p::StatusCode::kInvalidArgument) << w << " x " << h;
    EXPECT_THAT(s.message(), HasSubstr("bad size"));
  }
}

TEST(DecodeFrame, UnknownEncoding) {
  pong::v1::Frame wire = Packed(Pattern());
  wire.set_encoding(static_cast<pong::v1::FrameEncoding>(7));
  p2p::BitFrame out;
  const auto s = pong::client::DecodeFrame(wire, out);
  EXPECT_EQ(s.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("encoding 7"));
}

TEST(TakeFrame, SwapsPackedBytesWithoutCopying) {
  pong::v1::Frame wire = Packed(Pattern());
  const char* parsed = wire.data().data();
  std::string packed = "old";
  ASSERT_TRUE(pong::client::TakeFrame(wire, packed).ok());
  EXPECT_EQ(packed.data(), parsed) << "the frame's bytes were copied";
  EXPECT_EQ(wire.data(), "old");
  EXPECT_EQ(packed, PatternBytes());
}

TEST(TakeFrame, PacksBytesLeavingTheWireAlone) {
  pong::v1::Frame wire = Bytes(Pattern());
  const std::string sent = wire.data();
  std::string packed;
  ASSERT_TRUE(pong::client::TakeFrame(wire, packed).ok());
  EXPECT_EQ(wire.data(), sent);
  EXPECT_EQ(packed, PatternBytes());
}

pong::v1::Observation WireObservation(pong::v1::Frame frame) {
  pong::v1::Observation wire;
  wire.set_world_id(4);
  *wire.mutable_frame() = std::move(frame);
  wire.set_reward(-1);
  wire.set_terminated(true);
  wire.set_episode(2);
  wire.set_step(17);
  return wire;
}

TEST(Observation, TakeCopiesTheOutcomeAndViewsTheFrame) {
  Observation obs;
  EXPECT_EQ(obs.frame().pixel_count(), 0u);
  pong::v1::Observation wire = WireObservation(Packed(Pattern()));
  ASSERT_TRUE(obs.Take(wire).ok());
  EXPECT_EQ(obs.world_id, 4u);
  EXPECT_EQ(obs.reward, -1);
  EXPECT_TRUE(obs.terminated);
  EXPECT_FALSE(obs.truncated);
  EXPECT_TRUE(obs.episode_over());
  EXPECT_EQ(obs.episode, 2u);
  EXPECT_EQ(obs.step, 17u);
  EXPECT_EQ(obs.frame().width(), 37);
  EXPECT_EQ(obs.frame().height(), 9);
  EXPECT_EQ(p2p::BitFrame(obs.frame()), Pattern());
}

TEST(Observation, FailedTakeChangesNothing) {
  Observation obs;
  pong::v1::Observation good = WireObservation(Packed(Pattern()));
  ASSERT_TRUE(obs.Take(good).ok());
  pong::v1::Observation bad = WireObservation(Packed(Pattern()));
  bad.set_step(18);
  bad.mutable_frame()->set_width(74);
  EXPECT_EQ(obs.Take(bad).code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_EQ(obs.step, 17u);
  EXPECT_EQ(p2p::BitFrame(obs.frame()), Pattern());
}

TEST(ServerError, KeepsTheCodeAndTheMessage) {
  pong::v1::Error error;
  error.set_code(pong::v1::ERROR_CODE_NOT_FOUND);
  error.set_message("world 5 is not open");
  const auto s = pong::client::StatusFromError(error);
  EXPECT_EQ(s.code(), p2p::StatusCode::kNotFound);
  EXPECT_THAT(s.message(), HasSubstr("ERROR_CODE_NOT_FOUND"));
  EXPECT_THAT(s.message(), HasSubstr("world 5 is not open"));
}

TEST(ServerError, UnknownCodeIsInternal) {
  pong::v1::Error error;
  error.set_code(static_cast<pong::v1::ErrorCode>(99));
  error.set_message("from a newer server");
  const auto s = pong::client::StatusFromError(error);
  EXPECT_EQ(s.code(), p2p::StatusCode::kInternal);
  EXPECT_THAT(s.message(), HasSubstr("99"));
}

uint64_t NewEpisode(Client& client) {
  auto spec = client.CreateWorld({}, 1);
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_TRUE(client.Reset(spec->world_id()).ok());
  return spec->world_id();
}

TEST(Client, DeadEndpointIsUnavailable) {
  const auto start = Clock::now();
  auto client = Client::Connect("tcp://127.0.0.1:9", {.timeout_ms = 300});
  const auto waited = Clock::now() - start;
  ASSERT_FALSE(client.ok());
  EXPECT_EQ(client.status().code(), p2p::StatusCode::kUnavailable);
  EXPECT_THAT(client.status().message(), HasSubstr("tcp://127.0.0.1:9"));
  EXPECT_GE(waited, milliseconds(300));
  EXPECT_LT(waited, milliseconds(1300));
}

TEST(Client, HungServerIsUnavailableThenRecovers) {
  auto server = StartServer();
  auto client = Connect(server.endpoint(), 300);
  const uint64_t id = NewEpisode(client);
  ASSERT_EQ(kill(server.pid(), SIGSTOP), 0);
  const auto start = Clock::now();
  auto hung = client.Step(id, Action::kUp);
  const auto waited = Clock::now() - start;
  ASSERT_EQ(kill(server.pid(), SIGCONT), 0);
  EXPECT_EQ(hung.status().code(), p2p::StatusCode::kUnavailable);
  EXPECT_THAT(hung.status().message(), HasSubstr(server.endpoint()));
  EXPECT_LT(waited, milliseconds(1300));
  auto next = client.Step(id, Action::kUp);
  ASSERT_TRUE(next.ok()) << next.status().message();
  EXPECT_EQ(next->episode, 1u);
}

// The observations of `steps` steps of a fixed action pattern in a fresh world (NewEpisode's
// seed), reset whenever an episode ends.
std::vector<Observation> Trajectory(Client& client, int steps) {
  const uint64_t id = NewEpisode(client);
  std::vector<Observation> out;
  Observation obs;
  for (int i = 0; i < steps; ++i) {
    const auto action = static_cast<Action>((i / 3) % pong::client::kNumActions);
    const p2p::Status s = obs.terminated || obs.truncated ? client.Reset(id, std::nullopt, obs)
                                                          : client.Step(id, action, obs);
    EXPECT_TRUE(s.ok()) << s.message();
    out.push_back(obs);
  }
  return out;
}

// Busy-polling (the client's spin before each blocking receive, the server's before each wait
// for a request) changes when replies are picked up, never what they hold: the same steps give
// the same observations bit for bit as with both sides blocking, and a hung server is still
// reported after the client's timeout.
TEST(Client, BusyPollingGetsTheSameReplies) {
  auto blocking_server = StartServer();
  auto spinning_server = StartServer({"--busy-poll-us", "50"});
  auto blocking = Connect(blocking_server.endpoint());
  auto options = pong::client::ClientOptions{.timeout_ms = 300, .busy_poll_us = 200};
  auto spinning = Client::Connect(spinning_server.endpoint(), options);
  ASSERT_TRUE(spinning.ok()) << spinning.status().message();
  const std::vector<Observation> expected = Trajectory(blocking, 300);
  const std::vector<Observation> got = Trajectory(*spinning, 300);
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(got[i].step, expected[i].step);
    EXPECT_EQ(got[i].episode, expected[i].episode);
    EXPECT_EQ(got[i].reward, expected[i].reward);
    EXPECT_EQ(got[i].terminated, expected[i].terminated);
    EXPECT_EQ(p2p::BitFrame(got[i].frame()), p2p::BitFrame(expected[i].frame()));
  }
  ASSERT_EQ(kill(spinning_server.pid(), SIGSTOP), 0);
  const auto start = Clock::now();
  auto hung = spinning->Step(got.front().world_id, Action::kUp);
  const auto waited = Clock::now() - start;
  ASSERT_EQ(kill(spinning_server.pid(), SIGCONT), 0);
  EXPECT_EQ(hung.status().code(), p2p::StatusCode::kUnavailable);
  EXPECT_GE(waited, milliseconds(300));
  EXPECT_LT(waited, milliseconds(1300));
}

// A scripted server that answers late: a ROUTER socket on a free port answering each Step
// with the number of Steps it has seen, except that it holds its reply to the first Step until
// the next request arrives and then sends it just before that request's reply.
class LateServer {
 public:
  LateServer() : socket_(context_, zmq::socket_type::router) {
    socket_.set(zmq::sockopt::linger, 0);
    socket_.set(zmq::sockopt::rcvtimeo, 20);
    // As pong-server: a client's new socket takes over its routing id, so the held reply
    // reaches that socket and the client must tell it from the next one by its request id.
    socket_.set(zmq::sockopt::router_handover, true);
    socket_.bind("tcp://127.0.0.1:*");
    endpoint_ = socket_.get(zmq::sockopt::last_endpoint);
    thread_ = std::thread([this] { Serve(); });
  }
  ~LateServer() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return endpoint_; }

 private:
  void Serve() {
    uint32_t steps = 0;
    std::deque<std::pair<zmq::message_t, std::string>> held;
    while (!stop_) {
      zmq::message_t identity;
      zmq::message_t payload;
      if (!socket_.recv(identity)) continue;
      if (!identity.more() || !socket_.recv(payload)) continue;
      pong::v1::Request request;
      if (!request.ParseFromArray(payload.data(), static_cast<int>(payload.size()))) continue;
      pong::v1::Response response;
      response.set_request_id(request.request_id());
      if (request.has_handshake()) {
        response.mutable_handshake()->set_protocol_version(pong::v1::PROTOCOL_VERSION_1);
      } else {
        auto* obs = response.mutable_observation();
        obs->set_step(++steps);
        *obs->mutable_frame() = Packed(Pattern());
      }
      for (auto& [to, bytes] : held) Send(to, bytes);
      held.clear();
      if (steps == 1 && request.has_step()) {
        held.emplace_back(std::move(identity), response.SerializeAsString());
      } else {
        Send(identity, response.SerializeAsString());
      }
    }
  }
  void Send(zmq::message_t& identity, const std::string& bytes) {
    socket_.send(identity, zmq::send_flags::sndmore);
    socket_.send(zmq::buffer(bytes), zmq::send_flags::none);
  }

  zmq::context_t context_{1};
  zmq::socket_t socket_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(Client, LateReplyIsNotTakenForTheNext) {
  LateServer server;
  auto client = Connect(server.endpoint(), 200);
  auto first = client.Step(1, Action::kUp);
  EXPECT_EQ(first.status().code(), p2p::StatusCode::kUnavailable);
  auto second = client.Step(1, Action::kUp);
  ASSERT_TRUE(second.ok()) << second.status().message();
  EXPECT_EQ(second->step, 2u) << "the late reply to the first step was taken for the second";
  EXPECT_EQ(p2p::BitFrame(second->frame()), Pattern());
}

}  // namespace
