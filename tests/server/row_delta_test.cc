// FRAME_ENCODING_ROW_DELTA over the real pong-server binary, on the raw wire (the C++ client is
// not used to read the frames): a ROW_DELTA world and a PACKED_BITS world of the same seed give
// the same frames step for step through Step requests and Batch items, numbered 1, 2, 3...;
// Reset and Step.full_frame give ROW_RUNS key frames; a failed request does not advance the
// number; a real-time ROW_DELTA world is refused; the stream carries ROW_RUNS frames with no
// number; the handshake offers the encoding.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "pong/client/frame_decoding.h"
#include "pong/client/stream_subscriber.h"
#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "pong/v1/pong.pb.h"
#include "tests/server/row_delta_reference.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"
#include "tests/support/wire_peer.h"

namespace {

using pong::testing::StartServer;
using pong::testing::WirePeer;
using ::testing::HasSubstr;

constexpr auto kDelta = pong::v1::FRAME_ENCODING_ROW_DELTA;
constexpr auto kRuns = pong::v1::FRAME_ENCODING_ROW_RUNS;
constexpr auto kPacked = pong::v1::FRAME_ENCODING_PACKED_BITS;

// Sends `request` and returns its reply, a test failure when none came.
pong::v1::Response Call(WirePeer& peer, pong::v1::Request request) {
  auto reply = peer.Call(request);
  EXPECT_TRUE(reply.has_value()) << "no reply";
  return reply.value_or(pong::v1::Response{});
}

pong::v1::Request CreateRequest(uint64_t seed, pong::v1::FrameEncoding encoding,
                                double tick_rate_hz = 0) {
  pong::v1::Request request;
  request.mutable_create_world()->set_seed(seed);
  request.mutable_create_world()->set_encoding(encoding);
  request.mutable_create_world()->set_tick_rate_hz(tick_rate_hz);
  return request;
}

uint64_t Create(WirePeer& peer, uint64_t seed, pong::v1::FrameEncoding encoding) {
  const auto reply = Call(peer, CreateRequest(seed, encoding));
  EXPECT_TRUE(reply.has_create_world()) << reply.error().message();
  EXPECT_EQ(reply.create_world().spec().encoding(), encoding);
  return reply.create_world().spec().world_id();
}

pong::v1::Request ResetRequest(uint64_t world) {
  pong::v1::Request request;
  request.mutable_reset()->set_world_id(world);
  return request;
}

pong::v1::Request StepRequest(uint64_t world, pong::v1::Action action, bool full_frame = false) {
  pong::v1::Request request;
  request.mutable_step()->set_world_id(world);
  request.mutable_step()->set_action(action);
  request.mutable_step()->set_full_frame(full_frame);
  return request;
}

// A client's view of a ROW_DELTA world: the frame it holds and its number.
struct Held {
  p2p::BitFrame frame;
  uint64_t number = 0;

  // Takes `wire`, the world's next reply frame: a key frame decoded whole, a delta applied to
  // the held frame with the reference decoder. Its number must be the next one.
  void Take(const pong::v1::Frame& wire, bool expect_key) {
    ASSERT_EQ(wire.number(), number + 1) << "frames are numbered 1, 2, 3... in reply order";
    if (expect_key) {
      ASSERT_EQ(wire.encoding(), kRuns) << "a Reset's or a full_frame Step's is a key frame";
      ASSERT_TRUE(pong::client::DecodeFrame(wire, frame).ok());
    } else {
      ASSERT_EQ(wire.encoding(), kDelta);
      auto applied = pong::testing::ApplyRowDelta(frame, wire.data());
      ASSERT_TRUE(applied.ok()) << applied.status().message();
      frame = std::move(*applied);
    }
    number = wire.number();
  }
};

p2p::BitFrame Decoded(const pong::v1::Frame& wire) {
  EXPECT_EQ(wire.number(), 0u) << "only a ROW_DELTA world numbers its frames";
  p2p::BitFrame frame;
  EXPECT_TRUE(pong::client::DecodeFrame(wire, frame).ok());
  return frame;
}

TEST(RowDelta, TheHandshakeOffersIt) {
  auto server = StartServer();
  auto client = pong::testing::Connect(server);
  const auto& encodings = client.server_info().encodings();
  EXPECT_NE(std::find(encodings.begin(), encodings.end(), kDelta), encodings.end());
}

// Steps a ROW_DELTA and a PACKED_BITS world of the same seed with the same actions, by Step
// requests, Batch items (the ROW_DELTA world's now and then twice in one batch) and now and then
// a full frame: the frames held from the deltas are the packed ones, turn by turn.
TEST(RowDelta, FramesAreThePackedFramesStepForStep) {
  auto server = StartServer();
  WirePeer peer(server.endpoint());
  const uint64_t packed = Create(peer, 77, kPacked);
  const uint64_t delta = Create(peer, 77, kDelta);
  Held held;
  p2p::BitFrame packed_frame;
  const auto reset = [&] {
    const auto a = Call(peer, ResetRequest(packed));
    const auto b = Call(peer, ResetRequest(delta));
    ASSERT_TRUE(a.has_observation() && b.has_observation());
    packed_frame = Decoded(a.observation().frame());
    held.Take(b.observation().frame(), /*expect_key=*/true);
  };
  reset();
  ASSERT_EQ(held.number, 1u) << "the first Reset's frame is number 1";
  ASSERT_EQ(held.frame, packed_frame);
  p2p::Rng rng(3);
  int deltas = 0;
  for (int t = 0; t < 400; ++t) {
    SCOPED_TRACE(t);
    const auto action = static_cast<pong::v1::Action>(1 + rng.UniformInt(3));
    const bool full = t % 17 == 5;
    bool over = false;
    if (t % 3 == 0) {  // Step requests
      const auto a = Call(peer, StepRequest(packed, action));
      const auto b = Call(peer, StepRequest(delta, action, full));
      ASSERT_TRUE(a.has_observation() && b.has_observation()) << b.error().message();
      packed_frame = Decoded(a.observation().frame());
      held.Take(b.observation().frame(), full);
      EXPECT_EQ(b.observation().reward(), a.observation().reward());
      over = a.observation().terminated() || a.observation().truncated();
    } else {  // Batch items; every fourth batch steps the ROW_DELTA world twice
      const int repeat = t % 4 == 1 ? 2 : 1;
      pong::v1::Request batch;
      for (int k = 0; k < repeat; ++k) {
        *batch.mutable_batch()->add_items()->mutable_step() = StepRequest(packed, action).step();
        *batch.mutable_batch()->add_items()->mutable_step() =
            StepRequest(delta, action, full).step();
      }
      const auto reply = Call(peer, batch);
      ASSERT_EQ(reply.batch().results_size(), 2 * repeat) << reply.error().message();
      for (int k = 0; k < repeat; ++k) {
        const auto& a = reply.batch().results(2 * k);
        const auto& b = reply.batch().results(2 * k + 1);
        if (a.has_error()) {  // the episode ended at the first of two steps
          ASSERT_TRUE(b.has_error());
          EXPECT_EQ(a.error().code(), pong::v1::ERROR_CODE_FAILED_PRECONDITION);
          break;
        }
        ASSERT_TRUE(b.has_observation()) << b.error().message();
        packed_frame = Decoded(a.observation().frame());
        held.Take(b.observation().frame(), full);
        ASSERT_EQ(held.frame, packed_frame) << "item " << 2 * k + 1;
        over = a.observation().terminated() || a.observation().truncated();
      }
    }
    ASSERT_EQ(held.frame, packed_frame);
    deltas += full ? 0 : 1;
    if (over) reset();
  }
  EXPECT_GT(held.number, 400u);
  EXPECT_GT(deltas, 300);
}

TEST(RowDelta, AFailedRequestDoesNotAdvanceTheNumber) {
  auto server = StartServer();
  WirePeer peer(server.endpoint());
  const uint64_t world = Create(peer, 5, kDelta);
  // A Step before any Reset fails and sends no frame: the first Reset's is still number 1.
  EXPECT_EQ(Call(peer, StepRequest(world, pong::v1::ACTION_UP)).error().code(),
            pong::v1::ERROR_CODE_FAILED_PRECONDITION);
  Held held;
  held.Take(Call(peer, ResetRequest(world)).observation().frame(), true);
  ASSERT_EQ(held.number, 1u);
  held.Take(Call(peer, StepRequest(world, pong::v1::ACTION_UP)).observation().frame(), false);
  // An unknown action fails, alone and as a batch item, between two good steps.
  EXPECT_EQ(Call(peer, StepRequest(world, static_cast<pong::v1::Action>(7))).error().code(),
            pong::v1::ERROR_CODE_INVALID_ARGUMENT);
  pong::v1::Request batch;
  *batch.mutable_batch()->add_items()->mutable_step() =
      StepRequest(world, static_cast<pong::v1::Action>(7)).step();
  *batch.mutable_batch()->add_items()->mutable_step() =
      StepRequest(world, pong::v1::ACTION_DOWN).step();
  const auto reply = Call(peer, batch);
  ASSERT_EQ(reply.batch().results_size(), 2);
  EXPECT_TRUE(reply.batch().results(0).has_error());
  ASSERT_TRUE(reply.batch().results(1).has_observation());
  held.Take(reply.batch().results(1).observation().frame(), false);
  EXPECT_EQ(held.number, 3u);
  // A full frame, then deltas again against it.
  const auto full = Call(peer, StepRequest(world, pong::v1::ACTION_STEADY, true));
  held.Take(full.observation().frame(), true);
  EXPECT_EQ(held.number, 4u);
  const auto next = Call(peer, StepRequest(world, pong::v1::ACTION_STEADY));
  held.Take(next.observation().frame(), false);
  EXPECT_EQ(held.number, 5u);
}

TEST(RowDelta, ARealTimeWorldIsRefused) {
  auto server = StartServer();
  WirePeer peer(server.endpoint());
  const auto reply = Call(peer, CreateRequest(1, kDelta, 30));
  ASSERT_TRUE(reply.has_error());
  EXPECT_EQ(reply.error().code(), pong::v1::ERROR_CODE_INVALID_ARGUMENT);
  EXPECT_EQ(reply.error().message(),
            "FRAME_ENCODING_ROW_DELTA needs a lock-step world (tick_rate_hz 0); use "
            "FRAME_ENCODING_ROW_RUNS for a real-time one");
  // The server keeps serving: the same world in ROW_RUNS runs.
  EXPECT_TRUE(Call(peer, CreateRequest(1, kRuns, 30)).has_create_world());
}

TEST(RowDelta, TheStreamCarriesRowRunsFramesWithNoNumber) {
  auto server = StartServer();
  WirePeer peer(server.endpoint());
  const uint64_t world = Create(peer, 9, kDelta);
  Held held;
  held.Take(Call(peer, ResetRequest(world)).observation().frame(), true);
  auto sub = pong::client::StreamSubscriber::Connect(server.stream_endpoint(), world);
  ASSERT_TRUE(sub.ok()) << sub.status().message();
  // A subscription takes a moment to reach the server; step until frames flow, then drain
  // what is queued so that each frame below answers the step just sent.
  std::optional<pong::v1::StreamFrame> got;
  for (int i = 0; i < 200 && !got; ++i) {
    held.Take(Call(peer, StepRequest(world, pong::v1::ACTION_UP)).observation().frame(), false);
    got = sub->Next(20);
  }
  ASSERT_TRUE(got.has_value()) << "no streamed frame arrived";
  while (sub->Next(200)) {
  }
  for (int i = 0; i < 6; ++i) {
    const auto reply = Call(peer, StepRequest(world, pong::v1::ACTION_DOWN, i == 3));
    ASSERT_TRUE(reply.has_observation());
    held.Take(reply.observation().frame(), i == 3);
    auto frame = sub->Next(1000);
    ASSERT_TRUE(frame.has_value());
    const pong::v1::Frame& streamed = frame->observation().frame();
    EXPECT_EQ(streamed.encoding(), kRuns);
    EXPECT_EQ(streamed.number(), 0u);
    EXPECT_EQ(frame->observation().step(), reply.observation().step());
    EXPECT_EQ(Decoded(streamed), held.frame);
  }
}

TEST(RowDelta, AnUnknownEncodingIsRefusedNamingTheAcceptedOnes) {
  auto server = StartServer();
  WirePeer peer(server.endpoint());
  const auto reply = Call(peer, CreateRequest(1, static_cast<pong::v1::FrameEncoding>(5)));
  ASSERT_TRUE(reply.has_error());
  EXPECT_EQ(reply.error().code(), pong::v1::ERROR_CODE_INVALID_ARGUMENT);
  EXPECT_THAT(reply.error().message(), HasSubstr("FRAME_ENCODING_ROW_DELTA (4)"));
}

}  // namespace
