// Batches over the real pong-server binary, through the C++ client: a batch runs each item as
// the single Reset or Step would, items fail on their own, the limits refuse a batch whole,
// several batches can be in flight, stepped worlds still stream, and ROW_RUNS frames decode to
// the same pixels as PACKED_BITS.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "pong/client/batch.h"
#include "pong/client/client.h"
#include "pong/client/frame_decoding.h"
#include "pong/client/stream_subscriber.h"
#include "pong/common/rng.h"
#include "tests/support/server_process.h"
#include "tests/support/test_client.h"

namespace {

using pong::client::Action;
using pong::client::BatchItem;
using pong::client::BatchResult;
using pong::client::Client;
using pong::client::Observation;
using pong::testing::Connect;
using pong::testing::StartServer;
using ::testing::HasSubstr;

uint64_t CreateWorld(Client& client, uint64_t seed, const pong::v1::WorldConfig& config = {},
                     pong::v1::FrameEncoding encoding = pong::v1::FRAME_ENCODING_PACKED_BITS) {
  auto spec = client.CreateWorld(config, seed, encoding);
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  return spec.ok() ? spec->world_id() : 0;
}

TEST(Batch, HandshakeAdvertisesTheCapabilityTheLimitAndRowRuns) {
  auto server = StartServer({"--max-batch-items", "8"});
  auto client = Connect(server);
  const auto& info = client.server_info();
  const std::vector<std::string> caps(info.capabilities().begin(), info.capabilities().end());
  EXPECT_NE(std::find(caps.begin(), caps.end(), "batch"), caps.end());
  EXPECT_EQ(info.max_batch_items(), 8u);
  EXPECT_NE(std::find(info.encodings().begin(), info.encodings().end(),
                      pong::v1::FRAME_ENCODING_ROW_RUNS),
            info.encodings().end());
}

TEST(Batch, ItemsRunExactlyAsSingleRequestsAndCountAsSteps) {
  auto server = StartServer();
  auto client = Connect(server);
  constexpr int kWorlds = 5;
  std::vector<uint64_t> batched;
  std::vector<uint64_t> single;
  for (int i = 0; i < kWorlds; ++i) {
    batched.push_back(CreateWorld(client, 100 + i));
    single.push_back(CreateWorld(client, 100 + i));
  }
  std::vector<BatchItem> items;
  items.reserve(batched.size());
  for (uint64_t id : batched) items.push_back(BatchItem::Reset(id));
  std::vector<BatchResult> results;
  ASSERT_TRUE(client.RunBatch(items, results).ok());
  Observation obs;
  for (int i = 0; i < kWorlds; ++i) ASSERT_TRUE(client.Reset(single[i], std::nullopt, obs).ok());
  p2p::Rng rng(9);
  uint64_t steps = 0;
  for (int t = 0; t < 400; ++t) {
    items.clear();
    std::vector<Action> actions;
    for (int i = 0; i < kWorlds; ++i) {
      const auto action = static_cast<Action>(rng.UniformInt(3));
      actions.push_back(action);
      // A world whose episode ended is reset, by a reset item beside the other steps.
      const bool over = !results.empty() && results[i].observation.episode_over();
      items.push_back(over ? BatchItem::Reset(batched[i]) : BatchItem::Step(batched[i], action));
    }
    ASSERT_TRUE(client.RunBatch(items, results).ok());
    ASSERT_EQ(results.size(), items.size());
    for (int i = 0; i < kWorlds; ++i) {
      ASSERT_TRUE(results[i].status.ok()) << results[i].status.message();
      const Observation& got = results[i].observation;
      if (items[i].kind == BatchItem::Kind::kReset) {
        ASSERT_TRUE(client.Reset(single[i], std::nullopt, obs).ok());
      } else {
        ASSERT_TRUE(client.Step(single[i], actions[i], obs).ok());
        steps += 2;
      }
      ASSERT_EQ(got.world_id, batched[i]);
      ASSERT_EQ(p2p::BitFrame(got.frame()), p2p::BitFrame(obs.frame()))
          << "world " << i << " turn " << t;
      ASSERT_EQ(got.reward, obs.reward);
      ASSERT_EQ(got.terminated, obs.terminated);
      ASSERT_EQ(got.truncated, obs.truncated);
      ASSERT_EQ(got.episode, obs.episode);
      ASSERT_EQ(got.step, obs.step);
    }
  }
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->steps(), steps) << "every batch item's step is counted";
}

TEST(Batch, EachItemFailsOnItsOwn) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t good = CreateWorld(client, 1);
  const uint64_t fresh = CreateWorld(client, 2);
  const uint64_t closed = CreateWorld(client, 3);
  ASSERT_TRUE(client.Reset(good).ok());
  ASSERT_TRUE(client.CloseWorld(closed).ok());
  const std::vector<BatchItem> items = {
      BatchItem::Step(good, Action::kUp),     BatchItem::Step(987654, Action::kUp),
      BatchItem::Step(closed, Action::kDown), BatchItem::Step(good, static_cast<Action>(7)),
      BatchItem::Step(fresh, Action::kUp),    BatchItem::Reset(closed),
      BatchItem::Step(good, Action::kDown),
  };
  std::vector<BatchResult> results;
  ASSERT_TRUE(client.RunBatch(items, results).ok());
  ASSERT_EQ(results.size(), items.size());
  EXPECT_TRUE(results[0].status.ok()) << results[0].status.message();
  EXPECT_EQ(results[0].observation.step, 1u);
  EXPECT_EQ(results[1].status.code(), p2p::StatusCode::kNotFound);
  EXPECT_THAT(results[1].status.message(), HasSubstr("987654"));
  EXPECT_EQ(results[2].status.code(), p2p::StatusCode::kNotFound);
  EXPECT_EQ(results[3].status.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_THAT(results[3].status.message(), HasSubstr("action 8"));
  EXPECT_EQ(results[4].status.code(), p2p::StatusCode::kFailedPrecondition);
  EXPECT_EQ(results[5].status.code(), p2p::StatusCode::kNotFound);
  ASSERT_TRUE(results[6].status.ok()) << results[6].status.message();
  EXPECT_EQ(results[6].observation.step, 2u) << "the bad items between did not step the world";
  auto list = client.ListWorlds();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->steps(), 2u);
  EXPECT_EQ(list->errors(), 5u);
}

TEST(Batch, AnEmptyBatchGetsAnEmptyReply) {
  auto server = StartServer();
  auto client = Connect(server);
  std::vector<BatchResult> results(3);
  ASSERT_TRUE(client.RunBatch({}, results).ok());
  EXPECT_TRUE(results.empty());
}

TEST(Batch, OneItemOverTheLimitRefusesTheWholeBatch) {
  auto server = StartServer({"--max-batch-items", "4"});
  auto client = Connect(server);
  const uint64_t id = CreateWorld(client, 1);
  ASSERT_TRUE(client.Reset(id).ok());
  std::vector<BatchItem> items(5, BatchItem::Step(id, Action::kUp));
  std::vector<BatchResult> results;
  const auto refused = client.RunBatch(items, results);
  EXPECT_EQ(refused.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_THAT(refused.message(), HasSubstr("max_batch_items"));
  items.pop_back();
  ASSERT_TRUE(client.RunBatch(items, results).ok());
  EXPECT_EQ(results.back().observation.step, 4u) << "the refused batch ran nothing";
}

TEST(Batch, AReplyThatCouldOutgrowTheQueueLimitIsRefusedWhole) {
  // 64 KiB of replies per client: one 60,000-byte BYTES frame fits, two do not.
  auto server = StartServer({"--max-queued-bytes", "65536"});
  auto client = Connect(server);
  const uint64_t id = CreateWorld(client, 1, {}, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_TRUE(client.Reset(id).ok());
  std::vector<BatchItem> items(2, BatchItem::Step(id, Action::kUp));
  std::vector<BatchResult> results;
  const auto refused = client.RunBatch(items, results);
  EXPECT_EQ(refused.code(), p2p::StatusCode::kResourceExhausted);
  EXPECT_THAT(refused.message(), HasSubstr("max_queued_bytes"));
  items.pop_back();
  ASSERT_TRUE(client.RunBatch(items, results).ok());
  ASSERT_TRUE(results[0].status.ok()) << results[0].status.message();
  EXPECT_EQ(results[0].observation.step, 1u);
}

TEST(Batch, SeveralBatchesInFlightAnswerInOrder) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t a = CreateWorld(client, 1);
  const uint64_t b = CreateWorld(client, 2);
  ASSERT_TRUE(client.Reset(a).ok());
  ASSERT_TRUE(client.Reset(b).ok());
  for (int i = 0; i < 3; ++i) {
    const std::vector<BatchItem> items(static_cast<size_t>(i + 1), BatchItem::Step(a, Action::kUp));
    ASSERT_TRUE(client.SendBatch(items).ok());
  }
  const std::vector<BatchItem> last = {BatchItem::Step(b, Action::kDown)};
  ASSERT_TRUE(client.SendBatch(last).ok());
  EXPECT_EQ(client.batches_in_flight(), 4u);
  EXPECT_EQ(client.Step(a, Action::kUp).status().code(), p2p::StatusCode::kFailedPrecondition);
  std::vector<BatchResult> results;
  EXPECT_EQ(client.RunBatch(last, results).code(), p2p::StatusCode::kFailedPrecondition);
  uint32_t step = 0;
  for (size_t i = 0; i < 3; ++i) {
    ASSERT_TRUE(client.ReceiveBatch(results).ok());
    ASSERT_EQ(results.size(), i + 1);
    for (const auto& r : results) {
      ASSERT_TRUE(r.status.ok()) << r.status.message();
      EXPECT_EQ(r.observation.step, ++step);
    }
  }
  ASSERT_TRUE(client.ReceiveBatch(results).ok());
  ASSERT_EQ(results.size(), 1u);
  EXPECT_EQ(results[0].observation.world_id, b);
  EXPECT_EQ(client.batches_in_flight(), 0u);
  EXPECT_EQ(client.ReceiveBatch(results).code(), p2p::StatusCode::kFailedPrecondition);
  EXPECT_TRUE(client.Step(a, Action::kUp).ok());
}

TEST(Batch, SteppedWorldsStillStream) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t watched = CreateWorld(client, 1);
  const uint64_t other = CreateWorld(client, 2);
  std::vector<BatchResult> results;
  ASSERT_TRUE(
      client.RunBatch(std::vector{BatchItem::Reset(watched), BatchItem::Reset(other)}, results)
          .ok());
  auto sub = pong::client::StreamSubscriber::Connect(server.stream_endpoint(), watched);
  ASSERT_TRUE(sub.ok()) << sub.status().message();
  const std::vector<BatchItem> items = {BatchItem::Step(other, Action::kSteady),
                                        BatchItem::Step(watched, Action::kUp)};
  // A subscription takes a moment to reach the server; step until frames flow, then drain
  // what is queued so that each frame below answers the batch just sent.
  std::optional<pong::v1::StreamFrame> got;
  for (int i = 0; i < 200 && !got; ++i) {
    ASSERT_TRUE(client.RunBatch(items, results).ok());
    got = sub->Next(20);
  }
  ASSERT_TRUE(got.has_value()) << "no streamed frame arrived";
  while (sub->Next(200)) {
  }
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(client.RunBatch(items, results).ok());
    auto frame = sub->Next(1000);
    ASSERT_TRUE(frame.has_value());
    EXPECT_EQ(frame->observation().world_id(), watched);
    EXPECT_EQ(frame->action(), pong::v1::ACTION_UP);
    EXPECT_EQ(frame->observation().step(), results[1].observation.step);
    p2p::BitFrame decoded;
    ASSERT_TRUE(pong::client::DecodeFrame(frame->observation().frame(), decoded).ok());
    EXPECT_EQ(decoded, p2p::BitFrame(results[1].observation.frame()));
  }
}

// Steps a PACKED_BITS and a ROW_RUNS world of the same seed and config with the same actions,
// in batches: every frame must be the same.
void ExpectRowRunsMatchPacked(const pong::v1::WorldConfig& config) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t packed = CreateWorld(client, 77, config);
  const uint64_t runs = CreateWorld(client, 77, config, pong::v1::FRAME_ENCODING_ROW_RUNS);
  std::vector<BatchItem> items = {BatchItem::Reset(packed), BatchItem::Reset(runs)};
  std::vector<BatchResult> results;
  p2p::Rng rng(3);
  for (int t = 0; t < 300; ++t) {
    ASSERT_TRUE(client.RunBatch(items, results).ok());
    ASSERT_TRUE(results[0].status.ok() && results[1].status.ok());
    ASSERT_EQ(p2p::BitFrame(results[0].observation.frame()),
              p2p::BitFrame(results[1].observation.frame()))
        << "turn " << t;
    ASSERT_EQ(results[0].observation.reward, results[1].observation.reward);
    const bool over = results[0].observation.episode_over();
    const auto action = static_cast<Action>(rng.UniformInt(3));
    items = over ? std::vector{BatchItem::Reset(packed), BatchItem::Reset(runs)}
                 : std::vector{BatchItem::Step(packed, action), BatchItem::Step(runs, action)};
  }
}

TEST(Batch, RowRunsFramesAreThePackedFrames) { ExpectRowRunsMatchPacked({}); }

TEST(Batch, RowRunsFramesAreThePackedFramesWithPixelNoise) {
  pong::v1::WorldConfig noisy;
  noisy.set_pixel_noise(0.01);
  ExpectRowRunsMatchPacked(noisy);
}

}  // namespace
