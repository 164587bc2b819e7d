// FRAME_ENCODING_ROW_DELTA end to end against the real pong-server binary: the client's
// observations of a ROW_DELTA world are those of a PACKED_BITS world of the same seed and
// actions, through Step and through batches, and a lost base (a step the client did not see,
// a reply abandoned after a timeout) costs one error or none, then a full frame.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <string>
#include <vector>

#include "pong/client/batch.h"
#include "pong/client/client.h"
#include "pong/client/observation.h"
#include "pong/client/request_channel.h"
#include "pong/common/bit_frame.h"
#include "pong/v1/action_codec.h"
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

uint64_t NewWorld(Client& client, uint64_t seed, pong::v1::FrameEncoding encoding) {
  auto spec = client.CreateWorld({}, seed, encoding);
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_EQ(spec->encoding(), encoding);
  return spec->world_id();
}

Action ActionAt(int i) { return static_cast<Action>((i / 3) % pong::client::kNumActions); }

void ExpectSame(const Observation& got, const Observation& expected) {
  EXPECT_EQ(got.step, expected.step);
  EXPECT_EQ(got.episode, expected.episode);
  EXPECT_EQ(got.reward, expected.reward);
  EXPECT_EQ(got.terminated, expected.terminated);
  EXPECT_EQ(got.truncated, expected.truncated);
  EXPECT_EQ(p2p::BitFrame(got.frame()), p2p::BitFrame(expected.frame()));
}

// One step (a reset after an episode's end) of world `id` into `obs`.
p2p::Status Advance(Client& client, uint64_t id, int i, Observation& obs) {
  return obs.episode_over() ? client.Reset(id, std::nullopt, obs)
                            : client.Step(id, ActionAt(i), obs);
}

TEST(RowDelta, TheServerOffersIt) {
  auto server = StartServer();
  auto client = Connect(server);
  const auto& encodings = client.server_info().encodings();
  EXPECT_NE(std::find(encodings.begin(), encodings.end(), pong::v1::FRAME_ENCODING_ROW_DELTA),
            encodings.end());
}

TEST(RowDelta, StepsSeeWhatAPackedWorldOfTheSameSeedShows) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t packed = NewWorld(client, 42, pong::v1::FRAME_ENCODING_PACKED_BITS);
  const uint64_t delta = NewWorld(client, 42, pong::v1::FRAME_ENCODING_ROW_DELTA);
  Observation p;
  Observation d;
  ASSERT_TRUE(client.Reset(packed, std::nullopt, p).ok());
  ASSERT_TRUE(client.Reset(delta, std::nullopt, d).ok());
  ExpectSame(d, p);
  int episodes_ended = 0;
  for (int i = 0; i < 1500; ++i) {
    SCOPED_TRACE(i);
    episodes_ended += p.episode_over() ? 1 : 0;
    ASSERT_TRUE(Advance(client, packed, i, p).ok());
    const p2p::Status s = Advance(client, delta, i, d);
    ASSERT_TRUE(s.ok()) << s.message();
    ExpectSame(d, p);
  }
  EXPECT_GE(episodes_ended, 1);  // resets' key frames between the deltas
}

// `k` worlds of `encoding` (seeds 100, 101, ...) stepped by batches of `steps` ticks; each
// tick's observations.
std::vector<std::vector<Observation>> Batches(Client& client, pong::v1::FrameEncoding encoding,
                                              int k, int steps) {
  std::vector<uint64_t> worlds;
  std::vector<BatchItem> items;
  for (int i = 0; i < k; ++i) {
    worlds.push_back(NewWorld(client, 100 + static_cast<uint64_t>(i), encoding));
    items.push_back(BatchItem::Reset(worlds.back()));
  }
  std::vector<BatchResult> results;
  std::vector<std::vector<Observation>> ticks;
  for (int t = 0; t < steps; ++t) {
    const p2p::Status s = client.RunBatch(items, results);
    EXPECT_TRUE(s.ok()) << s.message();
    if (!s.ok()) break;
    ticks.emplace_back();
    for (int i = 0; i < k; ++i) {
      const BatchResult& r = results[static_cast<size_t>(i)];
      EXPECT_TRUE(r.status.ok()) << r.status.message();
      ticks.back().push_back(r.observation);
      items[static_cast<size_t>(i)] =
          r.observation.episode_over()
              ? BatchItem::Reset(worlds[static_cast<size_t>(i)])
              : BatchItem::Step(worlds[static_cast<size_t>(i)], ActionAt(t + i));
    }
  }
  return ticks;
}

TEST(RowDelta, BatchesSeeWhatPackedWorldsOfTheSameSeedsShow) {
  auto server = StartServer();
  auto client = Connect(server);
  const auto packed = Batches(client, pong::v1::FRAME_ENCODING_PACKED_BITS, 5, 600);
  const auto delta = Batches(client, pong::v1::FRAME_ENCODING_ROW_DELTA, 5, 600);
  ASSERT_EQ(delta.size(), packed.size());
  for (size_t t = 0; t < packed.size(); ++t) {
    for (size_t i = 0; i < packed[t].size(); ++i) {
      SCOPED_TRACE(testing::Message() << "tick " << t << ", world " << i);
      ExpectSame(delta[t][i], packed[t][i]);
    }
  }
}

// A raw Step through a RequestChannel advances the world without the client's frame cache
// seeing its frame: the next Step's delta is against a frame the client does not hold.
void StepBehindTheClientsBack(Client& client, uint64_t world, Action action) {
  pong::client::RequestChannel channel(client);
  pong::v1::Request request;
  request.mutable_step()->set_world_id(world);
  request.mutable_step()->set_action(pong::v1::ActionToProto(action));
  auto reply = channel.Call(request);
  ASSERT_TRUE(reply.ok()) << reply.status().message();
  EXPECT_EQ(reply->observation().frame().encoding(), pong::v1::FRAME_ENCODING_ROW_DELTA);
}

TEST(RowDelta, AStepWithAnUnknownBaseFailsOnceThenAFullFrameRecovers) {
  auto server = StartServer();
  auto client = Connect(server);
  const uint64_t packed = NewWorld(client, 7, pong::v1::FRAME_ENCODING_PACKED_BITS);
  const uint64_t delta = NewWorld(client, 7, pong::v1::FRAME_ENCODING_ROW_DELTA);
  Observation p;
  Observation d;
  ASSERT_TRUE(client.Reset(packed, std::nullopt, p).ok());
  ASSERT_TRUE(client.Reset(delta, std::nullopt, d).ok());  // frame 1
  ASSERT_TRUE(client.Step(delta, Action::kUp, d).ok());    // frame 2
  ASSERT_TRUE(client.Step(packed, Action::kUp, p).ok());
  StepBehindTheClientsBack(client, delta, Action::kUp);  // frame 3, unseen
  ASSERT_TRUE(client.Step(packed, Action::kUp, p).ok());
  const Observation before = d;
  const p2p::Status lost = client.Step(delta, Action::kDown, d);  // frame 4, against 3
  ASSERT_TRUE(client.Step(packed, Action::kDown, p).ok());
  EXPECT_EQ(lost.code(), p2p::StatusCode::kFailedPrecondition);
  EXPECT_THAT(lost.message(),
              HasSubstr("frame 4 is FRAME_ENCODING_ROW_DELTA against frame 3, but this client "
                        "holds frame 2; the next Step asks a full frame"));
  ExpectSame(d, before);  // unchanged by the failed step
  for (int i = 0; i < 50; ++i) {
    SCOPED_TRACE(i);
    ASSERT_TRUE(Advance(client, packed, i, p).ok());
    const p2p::Status s = Advance(client, delta, i, d);
    ASSERT_TRUE(s.ok()) << s.message();
    ExpectSame(d, p);
  }
}

TEST(RowDelta, ABatchItemWithAnUnknownBaseFailsAloneThenAFullFrameRecovers) {
  auto server = StartServer();
  auto client = Connect(server);
  std::vector<uint64_t> worlds;
  for (uint64_t seed : {3u, 4u, 5u}) {
    worlds.push_back(NewWorld(client, seed, pong::v1::FRAME_ENCODING_ROW_DELTA));
  }
  const uint64_t packed = NewWorld(client, 4, pong::v1::FRAME_ENCODING_PACKED_BITS);
  Observation p;
  ASSERT_TRUE(client.Reset(packed, std::nullopt, p).ok());
  std::vector<BatchItem> items;
  items.reserve(worlds.size());
  for (const uint64_t w : worlds) items.push_back(BatchItem::Reset(w));
  std::vector<BatchResult> results;
  ASSERT_TRUE(client.RunBatch(items, results).ok());
  for (size_t i = 0; i < worlds.size(); ++i) items[i] = BatchItem::Step(worlds[i], Action::kUp);
  ASSERT_TRUE(client.RunBatch(items, results).ok());
  ASSERT_TRUE(client.Step(packed, Action::kUp, p).ok());
  StepBehindTheClientsBack(client, worlds[1], Action::kUp);
  ASSERT_TRUE(client.Step(packed, Action::kUp, p).ok());
  ASSERT_TRUE(client.RunBatch(items, results).ok());
  ASSERT_TRUE(client.Step(packed, Action::kUp, p).ok());
  EXPECT_TRUE(results[0].status.ok()) << results[0].status.message();
  EXPECT_EQ(results[1].status.code(), p2p::StatusCode::kFailedPrecondition);
  EXPECT_THAT(results[1].status.message(), HasSubstr("the next Step asks a full frame"));
  EXPECT_TRUE(results[2].status.ok()) << results[2].status.message();
  for (int t = 0; t < 30; ++t) {
    ASSERT_TRUE(client.RunBatch(items, results).ok());
    ASSERT_TRUE(client.Step(packed, Action::kUp, p).ok());
    for (const BatchResult& r : results) ASSERT_TRUE(r.status.ok()) << r.status.message();
    SCOPED_TRACE(t);
    ExpectSame(results[1].observation, p);
    if (p.episode_over()) break;
  }
}

// A Step whose reply never comes (the server stopped past the client's timeout) may still have
// been taken by the server: the world's next Step asks a full frame, and sees what a packed
// world stepped as often shows.
TEST(RowDelta, AnAbandonedReplyCostsOneFullFrame) {
  auto server = StartServer();
  auto client = Connect(server, 300);
  const uint64_t packed = NewWorld(client, 9, pong::v1::FRAME_ENCODING_PACKED_BITS);
  const uint64_t delta = NewWorld(client, 9, pong::v1::FRAME_ENCODING_ROW_DELTA);
  Observation p;
  Observation d;
  ASSERT_TRUE(client.Reset(packed, std::nullopt, p).ok());
  ASSERT_TRUE(client.Reset(delta, std::nullopt, d).ok());
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(client.Step(packed, Action::kSteady, p).ok());
    ASSERT_TRUE(client.Step(delta, Action::kSteady, d).ok());
  }
  ASSERT_EQ(kill(server.pid(), SIGSTOP), 0);
  const p2p::Status hung = client.Step(delta, Action::kSteady, d);
  ASSERT_EQ(kill(server.pid(), SIGCONT), 0);
  EXPECT_EQ(hung.code(), p2p::StatusCode::kUnavailable);
  const p2p::Status next = client.Step(delta, Action::kSteady, d);
  ASSERT_TRUE(next.ok()) << next.message();
  // The stopped server took the abandoned step or not: step the packed world as often.
  while (p.step < d.step) ASSERT_TRUE(client.Step(packed, Action::kSteady, p).ok());
  ExpectSame(d, p);
  ASSERT_TRUE(client.Step(packed, Action::kUp, p).ok());
  ASSERT_TRUE(client.Step(delta, Action::kUp, d).ok());
  ExpectSame(d, p);
}

}  // namespace
