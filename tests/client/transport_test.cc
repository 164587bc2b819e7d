// The client over both transports of the embedded server: direct calls into the server in
// the process (InProcessTransport) and a ZeroMQ socket on inproc:// served by the server's own
// thread (ZmqTransport). Every typed call, raw pipelined requests and batches give the same
// answers, errors and ownership rules over both, and the same frames bit for bit.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "embedded/embedded_server.h"
#include "pong/client/batch.h"
#include "pong/client/client.h"
#include "pong/client/request_channel.h"
#include "pong/common/bit_frame.h"

namespace {

using pong::client::Action;
using pong::client::BatchItem;
using pong::client::BatchResult;
using pong::client::Client;
using pong::client::Context;
using pong::client::Observation;
using pong::server::EmbeddedServer;
using pong::server::EmbeddedTransport;
using ::testing::HasSubstr;

EmbeddedServer Start(EmbeddedTransport transport) {
  auto server = EmbeddedServer::Start(Context(), {.transport = transport});
  EXPECT_TRUE(server.ok()) << server.status().message();
  return std::move(server).value();
}

Client Connect(const EmbeddedServer& server, const std::string& name = "transport-test",
               int timeout_ms = 5000) {
  auto client =
      Client::Connect(server.endpoint(),
                      {.timeout_ms = timeout_ms, .context = server.context(), .client_name = name});
  EXPECT_TRUE(client.ok()) << client.status().message();
  return std::move(client).value();
}

std::string Name(EmbeddedTransport transport) {
  return transport == EmbeddedTransport::kInProcess ? "InProcess" : "Socket";
}

// A world with a started episode.
uint64_t NewEpisode(Client& client, uint64_t seed = 1) {
  auto spec = client.CreateWorld({}, seed);
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  EXPECT_TRUE(client.Reset(spec->world_id()).ok());
  return spec->world_id();
}

class Transport : public ::testing::TestWithParam<EmbeddedTransport> {
 protected:
  Transport() : server_(Start(GetParam())) {}
  EmbeddedServer server_;
};

INSTANTIATE_TEST_SUITE_P(Embedded, Transport,
                         ::testing::Values(EmbeddedTransport::kInProcess,
                                           EmbeddedTransport::kSocket),
                         [](const auto& param_info) { return Name(param_info.param); });

TEST_P(Transport, HandshakeAndLockStepSteps) {
  Client client = Connect(server_);
  EXPECT_EQ(client.server_info().server_name(), "pong-server (embedded)");
  EXPECT_EQ(client.endpoint(), server_.endpoint());
  const uint64_t id = NewEpisode(client);
  Observation obs;
  for (uint32_t step = 1; step <= 3; ++step) {
    ASSERT_TRUE(client.Step(id, Action::kUp, obs).ok());
    EXPECT_EQ(obs.step, step);
  }
  EXPECT_EQ(obs.world_id, id);
  EXPECT_EQ(obs.frame().width(), 300);
  EXPECT_EQ(obs.frame().height(), 200);
  ASSERT_TRUE(client.CloseWorld(id).ok());
  EXPECT_EQ(client.Step(id, Action::kUp).status().code(), p2p::StatusCode::kNotFound);
}

TEST_P(Transport, ServerErrorsKeepTheirCode) {
  Client client = Connect(server_);
  auto unknown = client.Reset(987654);
  EXPECT_EQ(unknown.status().code(), p2p::StatusCode::kNotFound);
  EXPECT_THAT(unknown.status().message(), HasSubstr("987654"));
  const uint64_t id = client.CreateWorld({}, 1)->world_id();
  EXPECT_EQ(client.Step(id, Action::kUp).status().code(), p2p::StatusCode::kFailedPrecondition);
  pong::v1::WorldConfig bad;
  bad.set_width(1);
  EXPECT_EQ(client.CreateWorld(bad, 1).status().code(), p2p::StatusCode::kInvalidArgument);
  const auto truth = client.GetGroundTruth(id);
  EXPECT_THAT(truth.status().message(), HasSubstr("ERROR_CODE_PERMISSION_DENIED"));
}

TEST_P(Transport, EachConnectionOwnsItsWorlds) {
  Client alice = Connect(server_, "alice");
  Client bob = Connect(server_, "bob");
  const uint64_t id = NewEpisode(alice);
  const auto stolen = bob.Step(id, Action::kUp);
  EXPECT_THAT(stolen.status().message(), HasSubstr("belongs to another client"));
  auto own = bob.ListWorlds();
  ASSERT_TRUE(own.ok()) << own.status().message();
  EXPECT_EQ(own->worlds_size(), 0);
  auto all = bob.ListWorlds(/*all_clients=*/true);
  ASSERT_TRUE(all.ok()) << all.status().message();
  ASSERT_EQ(all->worlds_size(), 1);
  EXPECT_FALSE(all->worlds(0).owned());
  EXPECT_TRUE(alice.Step(id, Action::kUp).ok());
}

TEST_P(Transport, PipelinedRepliesComeInOrder) {
  Client client = Connect(server_);
  const uint64_t id = NewEpisode(client);
  pong::client::RequestChannel channel(client);
  std::vector<uint64_t> sent;
  for (int i = 0; i < 10; ++i) {
    pong::v1::Request request;
    request.mutable_step()->set_world_id(id);
    request.mutable_step()->set_action(pong::v1::ACTION_UP);
    auto request_id = channel.Send(request);
    ASSERT_TRUE(request_id.ok()) << request_id.status().message();
    sent.push_back(*request_id);
  }
  for (int i = 0; i < 10; ++i) {
    auto reply = channel.Receive();
    ASSERT_TRUE(reply.ok()) << reply.status().message();
    EXPECT_EQ(reply->request_id(), sent[static_cast<size_t>(i)]);
    ASSERT_TRUE(reply->has_observation());
    EXPECT_EQ(reply->observation().step(), static_cast<uint32_t>(i + 1));
  }
}

TEST_P(Transport, CallSkipsUncollectedReplies) {
  Client client = Connect(server_);
  const uint64_t id = NewEpisode(client);
  pong::client::RequestChannel channel(client);
  for (int i = 0; i < 3; ++i) {
    pong::v1::Request request;
    request.mutable_step()->set_world_id(id);
    request.mutable_step()->set_action(pong::v1::ACTION_DOWN);
    ASSERT_TRUE(channel.Send(request).ok());
  }
  Observation obs;
  ASSERT_TRUE(client.Step(id, Action::kDown, obs).ok());
  EXPECT_EQ(obs.step, 4u);
  pong::v1::Request list;
  list.mutable_list_worlds();
  auto reply = channel.Call(list);
  ASSERT_TRUE(reply.ok()) << reply.status().message();
  EXPECT_EQ(reply->list_worlds().steps(), 4u);
}

TEST_P(Transport, MalformedRequestGetsAnErrorReply) {
  Client client = Connect(server_);
  pong::client::RequestChannel channel(client);
  pong::v1::Request empty;  // no kind
  auto reply = channel.Call(empty);
  EXPECT_EQ(reply.status().code(), p2p::StatusCode::kUnimplemented) << reply.status().message();
  EXPECT_TRUE(client.ListWorlds().ok());
}

TEST_P(Transport, BatchesAnswerEveryItemInOrder) {
  Client client = Connect(server_);
  const uint64_t a = client.CreateWorld({}, 1)->world_id();
  const uint64_t b = client.CreateWorld({}, 2)->world_id();
  std::vector<BatchResult> results;
  const std::vector<BatchItem> resets = {BatchItem::Reset(a), BatchItem::Reset(b)};
  ASSERT_TRUE(client.RunBatch(resets, results).ok());
  ASSERT_EQ(results.size(), 2u);
  EXPECT_TRUE(results[0].status.ok() && results[1].status.ok());
  const std::vector<BatchItem> steps = {BatchItem::Step(a, Action::kUp),
                                        BatchItem::Step(987654, Action::kUp),
                                        BatchItem::Step(b, Action::kDown)};
  ASSERT_TRUE(client.RunBatch(steps, results).ok());
  ASSERT_EQ(results.size(), 3u);
  ASSERT_TRUE(results[0].status.ok()) << results[0].status.message();
  EXPECT_EQ(results[0].observation.world_id, a);
  EXPECT_EQ(results[0].observation.step, 1u);
  EXPECT_EQ(results[1].status.code(), p2p::StatusCode::kNotFound);
  ASSERT_TRUE(results[2].status.ok()) << results[2].status.message();
  EXPECT_EQ(results[2].observation.world_id, b);
  // Several batches in flight: each reply answers its own batch.
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(client.SendBatch(std::vector<BatchItem>{BatchItem::Step(a, Action::kUp)}).ok());
  }
  EXPECT_EQ(client.batches_in_flight(), 3u);
  EXPECT_EQ(client.ListWorlds().status().code(), p2p::StatusCode::kFailedPrecondition);
  for (uint32_t step = 2; step <= 4; ++step) {
    ASSERT_TRUE(client.ReceiveBatch(results).ok());
    ASSERT_EQ(results.size(), 1u);
    EXPECT_EQ(results[0].observation.step, step);
  }
  EXPECT_EQ(client.batches_in_flight(), 0u);
  EXPECT_TRUE(client.ListWorlds().ok());
}

TEST_P(Transport, OverlongBatchIsRefusedWhole) {
  Client client = Connect(server_);
  const uint64_t id = NewEpisode(client);
  const std::vector<BatchItem> items(client.server_info().max_batch_items() + 1,
                                     BatchItem::Step(id, Action::kUp));
  std::vector<BatchResult> results;
  const p2p::Status refused = client.RunBatch(items, results);
  EXPECT_EQ(refused.code(), p2p::StatusCode::kInvalidArgument) << refused.message();
  Observation obs;
  ASSERT_TRUE(client.Step(id, Action::kUp, obs).ok());
  EXPECT_EQ(obs.step, 1u) << "a refused batch ran some of its items";
}

TEST_P(Transport, RealTimeWorldsRunOnTheClock) {
  Client client = Connect(server_);
  auto spec = client.CreateWorld({}, 1, pong::v1::FRAME_ENCODING_PACKED_BITS, 200);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  auto obs = client.Step(spec->world_id(), Action::kSteady);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  // 20 ticks are due; a loaded machine may run fewer, but the clock, not the request, runs it.
  EXPECT_GE(obs->step + 1000 * (obs->episode - 1), 5u);
}

TEST_P(Transport, ClientsOutlivingTheServerAreUnavailable) {
  std::optional<EmbeddedServer> server = Start(GetParam());
  Client client = Connect(*server, "outliving", 200);
  server.reset();
  const auto listed = client.ListWorlds();
  EXPECT_EQ(listed.status().code(), p2p::StatusCode::kUnavailable);
  EXPECT_THAT(listed.status().message(), HasSubstr("inproc://pong-embedded-"));
}

// Plays one world by a fixed script, single steps and batches mixed, recording every frame
// and outcome.
struct Played {
  std::vector<p2p::BitFrame> frames;
  std::vector<std::vector<double>> outcomes;  // reward, terminated, truncated, episode, step
};

void Record(const Observation& obs, Played& played) {
  p2p::BitFrame frame;
  frame.Assign(obs.frame());
  played.frames.push_back(std::move(frame));
  played.outcomes.push_back({obs.reward, static_cast<double>(obs.terminated),
                             static_cast<double>(obs.truncated), static_cast<double>(obs.episode),
                             static_cast<double>(obs.step)});
}

Played Play(EmbeddedTransport transport, pong::v1::FrameEncoding encoding) {
  const EmbeddedServer server = Start(transport);
  Client client = Connect(server);
  Played played;
  const uint64_t a = client.CreateWorld({}, 7, encoding)->world_id();
  const uint64_t b = client.CreateWorld({}, 8, encoding)->world_id();
  Observation obs_a;
  EXPECT_TRUE(client.Reset(a, std::nullopt, obs_a).ok());
  Record(obs_a, played);
  std::vector<BatchResult> results;
  EXPECT_TRUE(client.RunBatch(std::vector<BatchItem>{BatchItem::Reset(b, 9)}, results).ok());
  Observation obs_b = results[0].observation;
  Record(obs_b, played);
  const Action actions[] = {Action::kUp, Action::kDown, Action::kSteady};
  for (int i = 0; i < 1500; ++i) {
    const Action action = actions[(i * 7 + i / 13) % 3];
    if (i % 3 == 0) {
      const p2p::Status status = obs_a.episode_over() ? client.Reset(a, std::nullopt, obs_a)
                                                      : client.Step(a, action, obs_a);
      EXPECT_TRUE(status.ok()) << status.message();
      Record(obs_a, played);
      continue;
    }
    const std::vector<BatchItem> items = {
        obs_a.episode_over() ? BatchItem::Reset(a) : BatchItem::Step(a, action),
        obs_b.episode_over() ? BatchItem::Reset(b) : BatchItem::Step(b, actions[(i + 1) % 3])};
    EXPECT_TRUE(client.RunBatch(items, results).ok());
    for (const BatchResult& result : results) {
      EXPECT_TRUE(result.status.ok()) << result.status.message();
      Record(result.observation, played);
    }
    obs_a = results[0].observation;
    obs_b = results[1].observation;
  }
  return played;
}

TEST(Transports, GiveTheSameFramesBitForBit) {
  for (const auto encoding : {pong::v1::FRAME_ENCODING_PACKED_BITS,
                              pong::v1::FRAME_ENCODING_ROW_RUNS, pong::v1::FRAME_ENCODING_BYTES}) {
    const Played direct = Play(EmbeddedTransport::kInProcess, encoding);
    const Played socket = Play(EmbeddedTransport::kSocket, encoding);
    ASSERT_EQ(direct.frames.size(), socket.frames.size());
    for (size_t i = 0; i < direct.frames.size(); ++i) {
      ASSERT_EQ(direct.frames[i], socket.frames[i]) << "frame " << i << ", encoding " << encoding;
      ASSERT_EQ(direct.outcomes[i], socket.outcomes[i]) << "frame " << i;
    }
  }
}

TEST(InProcessTransport, RefusesRequestsBeyondThePipeliningLimit) {
  const EmbeddedServer server = Start(EmbeddedTransport::kInProcess);
  Client client = Connect(server);
  const uint32_t limit = client.server_info().max_pipelined_requests();
  pong::client::RequestChannel channel(client);
  for (uint32_t i = 0; i <= limit; ++i) {
    pong::v1::Request request;
    request.mutable_list_worlds();
    ASSERT_TRUE(channel.Send(request).ok());
  }
  for (uint32_t i = 0; i < limit; ++i) {
    auto reply = channel.Receive();
    ASSERT_TRUE(reply.ok()) << reply.status().message();
    ASSERT_TRUE(reply->has_list_worlds()) << "reply " << i;
  }
  auto refused = channel.Receive();
  ASSERT_TRUE(refused.ok()) << refused.status().message();
  ASSERT_TRUE(refused->has_error());
  EXPECT_EQ(refused->error().code(), pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED);
  auto listed = client.ListWorlds();
  ASSERT_TRUE(listed.ok()) << listed.status().message();
  EXPECT_EQ(listed->pipelining_rejected(), 1u);
}

// The replies queued unread count against the server's max_queued_bytes (64 MiB by default)
// over the in-process transport as over a socket: with batches of 1,024 and 200 resets, each
// answered with a BYTES frame (61 MB and 12 MB), waiting unread, a third request is refused
// unexecuted; once they are read, it runs.
TEST(InProcessTransport, RepliesWaitingUnreadCountAgainstTheQueuedBytes) {
  const EmbeddedServer server = Start(EmbeddedTransport::kInProcess);
  Client client = Connect(server);
  ASSERT_EQ(client.server_info().max_queued_bytes(), 64u << 20);
  auto spec = client.CreateWorld({}, 1, pong::v1::FRAME_ENCODING_BYTES);
  ASSERT_TRUE(spec.ok()) << spec.status().message();
  ASSERT_TRUE(client.Reset(spec->world_id()).ok());
  const auto batch = [&](int resets) {
    pong::v1::Request request;
    for (int i = 0; i < resets; ++i) {
      request.mutable_batch()->add_items()->mutable_reset()->set_world_id(spec->world_id());
    }
    return request;
  };
  pong::v1::Request large = batch(1024);
  pong::v1::Request small = batch(200);
  pong::client::RequestChannel channel(client);
  ASSERT_TRUE(channel.Send(large).ok());
  ASSERT_TRUE(channel.Send(small).ok());
  ASSERT_TRUE(channel.Send(small).ok());
  for (const int resets : {1024, 200}) {
    auto reply = channel.Receive();
    ASSERT_TRUE(reply.ok()) << reply.status().message();
    ASSERT_TRUE(reply->has_batch()) << reply->ShortDebugString().substr(0, 300);
    EXPECT_EQ(reply->batch().results_size(), resets);
  }
  auto refused = channel.Receive();
  ASSERT_TRUE(refused.ok()) << refused.status().message();
  ASSERT_TRUE(refused->has_error());
  EXPECT_EQ(refused->error().code(), pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED);
  EXPECT_NE(refused->error().message().find("max_queued_bytes"), std::string::npos)
      << refused->error().message();
  ASSERT_TRUE(channel.Send(small).ok());
  auto last = channel.Receive();
  ASSERT_TRUE(last.ok()) << last.status().message();
  ASSERT_TRUE(last->has_batch());
  ASSERT_EQ(last->batch().results_size(), 200);
  EXPECT_EQ(last->batch().results(199).observation().episode(), 1u + 1024 + 200 + 200)
      << "the refused batch ran nothing";
}

TEST(InProcessTransport, ReceiveWithNothingSentIsUnavailableAtOnce) {
  const EmbeddedServer server = Start(EmbeddedTransport::kInProcess);
  Client client = Connect(server, "idle", 5000);
  pong::client::RequestChannel channel(client);
  const auto start = std::chrono::steady_clock::now();
  const auto reply = channel.Receive();
  EXPECT_EQ(reply.status().code(), p2p::StatusCode::kUnavailable);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

TEST(InProcessTransport, ClientThreadsShareTheServer) {
  const EmbeddedServer server = Start(EmbeddedTransport::kInProcess);
  constexpr int kThreads = 4;
  constexpr int kSteps = 500;
  // Each thread plays its own world of the same seed: concurrent calls must give every thread
  // the frames a thread alone gets.
  std::vector<std::vector<p2p::BitFrame>> frames(kThreads);
  std::vector<std::thread> threads;
  threads.reserve(kThreads);
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&server, &frames, t] {
      Client client = Connect(server, "thread");
      const uint64_t id = NewEpisode(client, 5);
      Observation obs;
      std::vector<BatchResult> results;
      for (int i = 0; i < kSteps && !obs.episode_over(); ++i) {
        const Action action = i % 5 < 2 ? Action::kUp : Action::kDown;
        if (i % 2 == 0) {
          ASSERT_TRUE(client.Step(id, action, obs).ok());
        } else {
          ASSERT_TRUE(
              client.RunBatch(std::vector<BatchItem>{BatchItem::Step(id, action)}, results).ok());
          ASSERT_TRUE(results[0].status.ok());
          obs = results[0].observation;
        }
        p2p::BitFrame frame;
        frame.Assign(obs.frame());
        frames[static_cast<size_t>(t)].push_back(std::move(frame));
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  ASSERT_FALSE(frames[0].empty());
  for (int t = 1; t < kThreads; ++t) EXPECT_EQ(frames[static_cast<size_t>(t)], frames[0]);
}

}  // namespace
