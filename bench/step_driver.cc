#include "bench/step_driver.h"

#include <fmt/format.h>

#include <memory>
#include <vector>

#include "pong/client/batch.h"
#include "pong/client/client.h"
#include "pong/client/observation.h"
#include "pong/client/request_channel.h"
#include "pong/client/server_error.h"
#include "pong/common/rng.h"
#include "pong/v1/action_codec.h"

namespace pong::bench {
namespace {

namespace v1 = pong::v1;
using client::Action;
using client::BatchItem;
using client::BatchResult;
using client::Client;
using client::Observation;

// A client and the worlds of one row.
struct Session {
  Client client;
  std::vector<uint64_t> worlds;

  ~Session() {
    for (const uint64_t world : worlds) (void)client.CloseWorld(world);
  }
};

p2p::Result<std::unique_ptr<Session>> Open(const StepTarget& target, const RowShape& shape,
                                           uint64_t seed) {
  auto client = Client::Connect(target.endpoint, {.context = target.context,
                                                  .client_name = "pong-bench",
                                                  .server_public_key = target.server_public_key,
                                                  .client_secret_key = target.client_secret_key,
                                                  .busy_poll_us = target.busy_poll_us});
  if (!client.ok()) return client.status();
  std::unique_ptr<Session> session(new Session{std::move(*client), {}});
  for (int i = 0; i < shape.worlds(); ++i) {
    auto spec = session->client.CreateWorld({}, p2p::DeriveSeed(seed, "pong-bench/world", i),
                                            WireEncoding(shape.frames));
    if (!spec.ok()) return spec.status();
    session->worlds.push_back(spec->world_id());
  }
  return session;
}

Action RandomAction(p2p::Rng& rng) {
  return static_cast<Action>(rng.UniformInt(client::kNumActions));
}

// Writes world `world`'s next request (a Request or a BatchItem) into `request`: a Reset after
// an episode's end, else a Step with a random action.
template <typename Message>
void WriteNext(uint64_t world, bool reset, p2p::Rng& rng, Message& request) {
  request.Clear();
  if (reset) {
    request.mutable_reset()->set_world_id(world);
    return;
  }
  request.mutable_step()->set_world_id(world);
  request.mutable_step()->set_action(
      v1::ActionToProto(p2p::ActionFromIndex(static_cast<int>(rng.UniformInt(p2p::kNumActions)))));
}

// The observation a single request's reply carries, or why there is none.
p2p::Status TakeObservation(p2p::Result<v1::Response>& reply, uint64_t world, Observation& obs) {
  if (!reply.ok()) return reply.status();
  if (reply->has_error()) return client::StatusFromError(reply->error());
  if (!reply->has_observation() || reply->observation().world_id() != world) {
    return p2p::Status(
        p2p::StatusCode::kInternal,
        fmt::format("reply {} carries no observation of world {}", reply->request_id(), world));
  }
  return obs.Take(*reply->mutable_observation());
}

p2p::Result<RowFigures> LockStep(Session& s, const RowTiming& timing, pid_t server, p2p::Rng& rng) {
  const uint64_t world = s.worlds.front();
  Observation obs;
  bool reset = true;
  RoundTripLog log(timing, server);
  while (log.running()) {
    const Clock::time_point sent = Clock::now();
    const p2p::Status status = reset ? s.client.Reset(world, std::nullopt, obs)
                                     : s.client.Step(world, RandomAction(rng), obs);
    if (!status.ok()) return status;
    log.Add(sent, 1);
    reset = obs.episode_over();
  }
  return log.Figures();
}

p2p::Result<RowFigures> Batched(Session& s, const RowTiming& timing, pid_t server, p2p::Rng& rng) {
  std::vector<BatchItem> items;
  for (const uint64_t world : s.worlds) items.push_back(BatchItem::Reset(world));
  std::vector<BatchResult> results;
  RoundTripLog log(timing, server);
  while (log.running()) {
    const Clock::time_point sent = Clock::now();
    if (auto status = s.client.RunBatch(items, results); !status.ok()) return status;
    log.Add(sent, static_cast<int>(items.size()));
    for (size_t i = 0; i < items.size(); ++i) {
      if (!results[i].status.ok()) return results[i].status;
      items[i] = results[i].observation.episode_over()
                     ? BatchItem::Reset(s.worlds[i])
                     : BatchItem::Step(s.worlds[i], RandomAction(rng));
    }
  }
  return log.Figures();
}

p2p::Result<RowFigures> Pipelined(Session& s, const RowTiming& timing, pid_t server,
                                  p2p::Rng& rng) {
  client::RequestChannel channel(s.client);
  const size_t depth = s.worlds.size();
  std::vector<char> reset(depth, 1);
  std::vector<Clock::time_point> sent(depth);
  v1::Request request;
  const auto send = [&](size_t i) -> p2p::Status {
    WriteNext(s.worlds[i], reset[i] != 0, rng, request);
    sent[i] = Clock::now();
    return channel.Send(request).status();
  };
  for (size_t i = 0; i < depth; ++i) {
    if (auto status = send(i); !status.ok()) return status;
  }
  Observation obs;
  RoundTripLog log(timing, server);
  // Replies come in request order, so the next one answers world i.
  for (size_t i = 0; log.running(); i = (i + 1) % depth) {
    auto reply = channel.Receive();
    if (auto status = TakeObservation(reply, s.worlds[i], obs); !status.ok()) return status;
    log.Add(sent[i], 1);
    reset[i] = obs.episode_over() ? 1 : 0;
    if (auto status = send(i); !status.ok()) return status;
  }
  for (size_t i = 0; i < depth; ++i) {
    if (auto reply = channel.Receive(); !reply.ok()) return reply.status();
  }
  return log.Figures();
}

}  // namespace

p2p::Result<RowFigures> RunStepRow(const StepTarget& target, const RowShape& shape,
                                   const RowTiming& timing, uint64_t seed) {
  auto session = Open(target, shape, seed);
  if (!session.ok()) return session.status();
  p2p::Rng rng(p2p::DeriveSeed(seed, "pong-bench/actions"));
  switch (shape.mode) {
    case Mode::kLockStep:
      return LockStep(**session, timing, target.server_pid, rng);
    case Mode::kPipelined:
      return Pipelined(**session, timing, target.server_pid, rng);
    case Mode::kBatch:
      return Batched(**session, timing, target.server_pid, rng);
  }
  return p2p::InvalidArgument("unknown mode");
}

p2p::Result<PayloadSizes> MeasurePayloadSizes(const StepTarget& target, const RowShape& shape,
                                              uint64_t seed) {
  const RowShape one_world = {.transport = shape.transport,
                              .mode = shape.mode,
                              .k = shape.mode == Mode::kBatch ? shape.k : 1,
                              .frames = shape.frames};
  auto session = Open(target, one_world, seed);
  if (!session.ok()) return session.status();
  Session& s = **session;
  client::RequestChannel channel(s.client);
  p2p::Rng rng(p2p::DeriveSeed(seed, "pong-bench/actions"));
  std::vector<char> reset(s.worlds.size(), 1);
  v1::Request request;
  uint64_t request_bytes = 0;
  uint64_t reply_bytes = 0;
  constexpr int kRoundTrips = 64;
  for (int n = 0; n < kRoundTrips; ++n) {
    request.Clear();
    if (shape.mode == Mode::kBatch) {
      for (size_t i = 0; i < s.worlds.size(); ++i) {
        WriteNext(s.worlds[i], reset[i] != 0, rng, *request.mutable_batch()->add_items());
      }
    } else {
      WriteNext(s.worlds.front(), reset.front() != 0, rng, request);
    }
    auto reply = channel.Call(request);
    if (!reply.ok()) return reply.status();
    request_bytes += request.ByteSizeLong();
    reply_bytes += reply->ByteSizeLong();
    if (shape.mode == Mode::kBatch) {
      if (reply->batch().results_size() != static_cast<int>(s.worlds.size())) {
        return p2p::Status(p2p::StatusCode::kInternal, "a batch reply has the wrong item count");
      }
      for (size_t i = 0; i < s.worlds.size(); ++i) {
        const v1::BatchResult& result = reply->batch().results(static_cast<int>(i));
        if (result.has_error()) return client::StatusFromError(result.error());
        reset[i] = result.observation().terminated() || result.observation().truncated() ? 1 : 0;
      }
    } else {
      const v1::Observation& obs = reply->observation();
      reset.front() = obs.terminated() || obs.truncated() ? 1 : 0;
    }
  }
  return PayloadSizes{.request_bytes = static_cast<uint32_t>(request_bytes / kRoundTrips),
                      .reply_bytes = static_cast<uint32_t>(reply_bytes / kRoundTrips)};
}

}  // namespace pong::bench
