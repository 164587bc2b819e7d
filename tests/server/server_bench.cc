// Round-trip cost of one Step through the whole stack: client encode -> ZeroMQ -> server decode
// -> world step + render -> encode -> ZeroMQ -> client decode. Over inproc (the embedded
// server of bootstrap-agent) and TCP loopback (a server thread on a TCP port), plus the
// service alone (no transport) to show what the sockets cost. Then batches: world-steps/s of
// Client::RunBatch for K worlds per request, packed and row-run frames (the service alone also
// ROW_DELTA); and the frame encodings alone: bytes per frame and the cost to encode and decode
// one, and a world's successive frames encoded whole (ROW_RUNS) or as what changed (ROW_DELTA).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <thread>
#include <vector>
#include <zmq.hpp>

#include "client/embedding/zmq_context.h"
#include "embedded/embedded_server.h"
#include "pong/client/batch.h"
#include "pong/client/client.h"
#include "pong/client/frame_decoding.h"
#include "server/codec.h"
#include "server/server.h"
#include "server/world/world.h"

namespace {

// A server on a thread of this process bound at a TCP endpoint, in the client's context (one
// I/O thread for both sides, like the embedded server), with `threads` threads serving.
class TcpServerThread {
 public:
  explicit TcpServerThread(const pong::client::Context& context, uint32_t threads = 1)
      : context_(context) {
    pong::server::ServerOptions options;
    options.bind = "tcp://127.0.0.1:*";
    options.stream.clear();
    options.threads = threads;
    server_ = std::move(pong::server::Server::Create(context_.native().zmq, options)).value();
    thread_ = std::thread([this] { server_->Run(stop_); });
  }
  ~TcpServerThread() {
    stop_ = true;
    thread_.join();
  }
  const std::string& endpoint() const { return server_->endpoint(); }

 private:
  pong::client::Context context_;
  std::unique_ptr<pong::server::Server> server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

void StepLoop(benchmark::State& state, const std::string& endpoint,
              const pong::client::Context& context) {
  auto client = std::move(pong::client::Client::Connect(endpoint, {.context = context})).value();
  const uint64_t id = client.CreateWorld({}, 1)->world_id();
  (void)client.Reset(id);
  pong::client::Observation obs;
  int i = 0;
  for (auto _ : state) {
    const auto action = static_cast<pong::client::Action>(i++ % 3);
    if (!client.Step(id, action, obs).ok()) state.SkipWithError("step failed");
    if (obs.episode_over()) {
      state.PauseTiming();
      (void)client.Reset(id);
      state.ResumeTiming();
    }
  }
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_StepInproc(benchmark::State& state) {
  auto server = std::move(pong::server::EmbeddedServer::Start(pong::client::Context())).value();
  StepLoop(state, server.endpoint(), server.context());
}

void BM_StepTcpLoopback(benchmark::State& state) {
  const pong::client::Context context;
  TcpServerThread server(context);
  StepLoop(state, server.endpoint(), context);
}

// The service alone answering one serialized lock-step Step of a world in `encoding` per
// iteration (resetting the world at its episodes' ends); after_step(response) sees each reply.
// `metrics`: the service counts its request metrics (pong-server --metrics).
template <typename AfterStep>
void ServiceStepLoop(benchmark::State& state, pong::v1::FrameEncoding encoding,
                     AfterStep after_step, bool metrics = false) {
  pong::server::WorldService service({.metrics = metrics}, nullptr);
  const pong::server::Caller caller{.client = "connection:bench"};
  pong::v1::Request request;
  pong::v1::Response response;
  request.mutable_create_world()->set_seed(1);
  request.mutable_create_world()->set_encoding(encoding);
  service.Handle(request, pong::server::Clock::now(), caller, response);
  const uint64_t id = response.create_world().spec().world_id();
  pong::v1::Request reset;
  reset.mutable_reset()->set_world_id(id);
  service.Handle(reset, pong::server::Clock::now(), caller, response);
  pong::v1::Request step;
  step.mutable_step()->set_world_id(id);
  std::string bytes;
  int i = 0;
  for (auto _ : state) {
    step.mutable_step()->set_action(static_cast<pong::v1::Action>(1 + i++ % 3));
    step.SerializeToString(&bytes);
    service.HandleBytes(bytes.data(), bytes.size(), pong::server::Clock::now(), caller, response);
    after_step(response);
    if (response.observation().terminated() || response.observation().truncated()) {
      service.Handle(reset, pong::server::Clock::now(), caller, response);
    }
  }
  if (!response.has_observation()) state.SkipWithError("no observation in the reply");
}

// Without and with the request metrics (state.range(0)): what --metrics adds to a Step.
void BM_ServiceStepNoTransport(benchmark::State& state) {
  ServiceStepLoop(
      state, pong::v1::FRAME_ENCODING_PACKED_BITS,
      [](const pong::v1::Response& response) { benchmark::DoNotOptimize(response); },
      state.range(0) != 0);
}

// What pong-server does for one lock-step Step besides ZeroMQ: the request's parse, the
// world's step and render, the frame's encoding (state.range(0)) into the Response, and the
// Response serialized into the zmq::message_t that is sent (server::Server::Impl::Reply). The
// rest of a lock-step round trip (~100 us over tcp here) is the transport's.
void BM_ServiceStepReplyNoTransport(benchmark::State& state) {
  size_t reply_bytes = 0;
  ServiceStepLoop(state, static_cast<pong::v1::FrameEncoding>(state.range(0)),
                  [&](const pong::v1::Response& response) {
                    zmq::message_t payload(response.ByteSizeLong());
                    response.SerializeWithCachedSizesToArray(payload.data<uint8_t>());
                    reply_bytes = payload.size();
                    benchmark::DoNotOptimize(payload.data());
                  });
  state.counters["reply_bytes"] = static_cast<double>(reply_bytes);
}

// The service alone answering one serialized Batch of K = state.range(0) steps of worlds in
// encoding state.range(1) per iteration, and serializing its reply: the server's cost per
// item, without sockets.
void BM_ServiceBatchNoTransport(benchmark::State& state) {
  const auto k = static_cast<int>(state.range(0));
  pong::server::WorldService service({}, nullptr);
  const pong::server::Caller caller{.client = "connection:bench"};
  pong::v1::Request request;
  pong::v1::Response response;
  pong::v1::Request batch;
  for (int i = 0; i < k; ++i) {
    auto* create = request.mutable_create_world();
    create->set_seed(1 + static_cast<uint64_t>(i));
    create->set_encoding(static_cast<pong::v1::FrameEncoding>(state.range(1)));
    service.Handle(request, pong::server::Clock::now(), caller, response);
    batch.mutable_batch()->add_items()->mutable_reset()->set_world_id(
        response.create_world().spec().world_id());
  }
  std::string bytes;
  std::string out;
  batch.SerializeToString(&bytes);
  service.HandleBytes(bytes.data(), bytes.size(), pong::server::Clock::now(), caller, response);
  int t = 0;
  for (auto _ : state) {
    // Worlds whose episode ended are reset by their item of the next batch.
    for (int i = 0; i < k; ++i) {
      const auto& obs = response.batch().results(i).observation();
      auto* item = batch.mutable_batch()->mutable_items(i);
      const uint64_t id = obs.world_id();
      if (obs.terminated() || obs.truncated()) {
        item->mutable_reset()->set_world_id(id);
      } else {
        item->mutable_step()->set_world_id(id);
        item->mutable_step()->set_action(static_cast<pong::v1::Action>(1 + (t + i) % 3));
      }
    }
    ++t;
    batch.SerializeToString(&bytes);
    service.HandleBytes(bytes.data(), bytes.size(), pong::server::Clock::now(), caller, response);
    response.SerializeToString(&out);
    benchmark::DoNotOptimize(out);
  }
  state.counters["world_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * k, benchmark::Counter::kIsRate);
  state.counters["reply_bytes"] = static_cast<double>(out.size());
}

// Steps K = state.range(0) worlds (encoding state.range(1)) with one RunBatch per iteration;
// a world whose episode ended is reset by its item of the next batch, as an agent would.
void BatchLoop(benchmark::State& state, const std::string& endpoint,
               const pong::client::Context& context) {
  const auto k = static_cast<size_t>(state.range(0));
  const auto encoding = static_cast<pong::v1::FrameEncoding>(state.range(1));
  auto client = std::move(pong::client::Client::Connect(endpoint, {.context = context})).value();
  std::vector<uint64_t> worlds;
  std::vector<pong::client::BatchItem> items;
  for (size_t i = 0; i < k; ++i) {
    worlds.push_back(client.CreateWorld({}, 1 + i, encoding)->world_id());
    items.push_back(pong::client::BatchItem::Reset(worlds.back()));
  }
  std::vector<pong::client::BatchResult> results;
  if (!client.RunBatch(items, results).ok()) state.SkipWithError("reset batch failed");
  int t = 0;
  for (auto _ : state) {
    for (size_t i = 0; i < k; ++i) {
      items[i] = results[i].observation.episode_over()
                     ? pong::client::BatchItem::Reset(worlds[i])
                     : pong::client::BatchItem::Step(
                           worlds[i], static_cast<pong::client::Action>((t + i) % 3));
    }
    ++t;
    if (!client.RunBatch(items, results).ok()) state.SkipWithError("batch failed");
  }
  state.counters["world_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * k), benchmark::Counter::kIsRate);
}

void BM_RunBatchInproc(benchmark::State& state) {
  auto server = std::move(pong::server::EmbeddedServer::Start(pong::client::Context())).value();
  BatchLoop(state, server.endpoint(), server.context());
}

void BM_RunBatchTcpLoopback(benchmark::State& state) {
  const pong::client::Context context;
  TcpServerThread server(context);
  BatchLoop(state, server.endpoint(), context);
}

// Lock-step steps, and K = state.range(0) worlds per batch, over TCP against a server of
// state.range(1) (resp. state.range(2)) threads: what the shard threads gain, and that one
// world's round trip costs no more with them.
void BM_StepTcpLoopbackThreads(benchmark::State& state) {
  const pong::client::Context context;
  TcpServerThread server(context, static_cast<uint32_t>(state.range(0)));
  StepLoop(state, server.endpoint(), context);
}

void BM_RunBatchTcpLoopbackThreads(benchmark::State& state) {
  const pong::client::Context context;
  TcpServerThread server(context, static_cast<uint32_t>(state.range(2)));
  BatchLoop(state, server.endpoint(), context);
}

// A 300 x 200 frame of the default world some steps into an episode; with pixel noise
// state.range(1) / 1000.
p2p::BitFrame TypicalFrame(int64_t noise_per_mille) {
  pong::world::WorldConfig config;
  config.pixel_noise = static_cast<double>(noise_per_mille) / 1000;
  auto world = std::move(pong::world::World::Create(config, 3)).value();
  world.Reset();
  for (int i = 0; i < 20; ++i) world.Step(pong::world::Action::kUp);
  p2p::BitFrame frame;
  world.Render(frame);
  return frame;
}

// Encodes a typical frame in encoding state.range(0), with pixel noise state.range(1) / 1000.
void BM_EncodeFrame(benchmark::State& state) {
  const auto encoding = static_cast<pong::v1::FrameEncoding>(state.range(0));
  const p2p::BitFrame frame = TypicalFrame(state.range(1));
  pong::v1::Frame wire;
  for (auto _ : state) {
    pong::server::EncodeFrame(frame, encoding, wire);
    benchmark::DoNotOptimize(wire);
  }
  state.counters["bytes_per_frame"] = static_cast<double>(wire.data().size());
}

// Decodes it into a BitFrame (a copy of PACKED_BITS, drawing ROW_RUNS).
void BM_DecodeFrame(benchmark::State& state) {
  const auto encoding = static_cast<pong::v1::FrameEncoding>(state.range(0));
  const p2p::BitFrame frame = TypicalFrame(state.range(1));
  pong::v1::Frame wire;
  pong::server::EncodeFrame(frame, encoding, wire);
  p2p::BitFrame decoded;
  for (auto _ : state) {
    if (!pong::client::DecodeFrame(wire, decoded).ok()) state.SkipWithError("decode failed");
    benchmark::DoNotOptimize(decoded);
  }
  if (decoded != frame) state.SkipWithError("decoded frame differs");
  state.counters["bytes_per_frame"] = static_cast<double>(wire.data().size());
}

// A world's successive frames, encoded as its replies are: ROW_RUNS (state.range(0) = 3) by the
// world's RowRunEncoder, or ROW_DELTA (4) against the previous frame; pixel noise state.range(1)
// / 1000. 600 frames of play with random actions, cycled.
void BM_EncodeWorldFrames(benchmark::State& state) {
  const auto encoding = static_cast<pong::v1::FrameEncoding>(state.range(0));
  pong::world::WorldConfig config;
  config.pixel_noise = static_cast<double>(state.range(1)) / 1000;
  auto world = std::move(pong::world::World::Create(config, 3)).value();
  world.Reset();
  std::vector<p2p::BitFrame> frames;
  for (int t = 0; t < 600; ++t) {
    frames.push_back(world.Render());
    if (world.episode_over()) {
      world.Reset();
    } else {
      world.Step(static_cast<pong::world::Action>(t % 3));
    }
  }
  pong::server::RowRunEncoder encoder;
  pong::v1::Frame wire;
  pong::server::EncodeDeltaFrame(frames.back(), 1, /*key=*/true, encoder, wire);
  size_t i = 0;
  uint64_t bytes = 0;
  for (auto _ : state) {
    const p2p::BitFrame& frame = frames[i];
    i = i + 1 == frames.size() ? 0 : i + 1;
    if (encoding == pong::v1::FRAME_ENCODING_ROW_DELTA) {
      pong::server::EncodeDeltaFrame(frame, 2, /*key=*/false, encoder, wire);
    } else {
      pong::server::EncodeFrame(frame, encoding, encoder, wire);
    }
    bytes += wire.data().size();
    benchmark::DoNotOptimize(wire);
  }
  state.counters["bytes_per_frame"] =
      static_cast<double>(bytes) / static_cast<double>(std::max<int64_t>(1, state.iterations()));
}

// Takes a ROW_RUNS frame into a packed string as Observation::Take does: drawn in one pass
// (DecodeFrame checks first, then draws), with pixel noise state.range(0) / 1000.
void BM_TakeRowRunsFrame(benchmark::State& state) {
  const p2p::BitFrame frame = TypicalFrame(state.range(0));
  pong::v1::Frame wire;
  pong::server::EncodeFrame(frame, pong::v1::FRAME_ENCODING_ROW_RUNS, wire);
  std::string packed;
  for (auto _ : state) {
    if (!pong::client::TakeFrame(wire, packed).ok()) state.SkipWithError("take failed");
    benchmark::DoNotOptimize(packed);
  }
  if (!std::equal(frame.bytes().begin(), frame.bytes().end(),
                  reinterpret_cast<const uint8_t*>(packed.data()))) {
    state.SkipWithError("taken frame differs");
  }
  state.counters["bytes_per_frame"] = static_cast<double>(wire.data().size());
}

void BatchArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"K", "encoding"});
  for (int64_t encoding :
       {pong::v1::FRAME_ENCODING_PACKED_BITS, pong::v1::FRAME_ENCODING_ROW_RUNS}) {
    for (int64_t k : {1, 16, 64, 256}) b->Args({k, encoding});
  }
}

// BatchArgs, and ROW_DELTA (which the service alone runs: the client library's batches are read
// in its own encodings).
void ServiceBatchArgs(benchmark::internal::Benchmark* b) {
  BatchArgs(b);
  for (int64_t k : {1, 16, 64, 256}) b->Args({k, pong::v1::FRAME_ENCODING_ROW_DELTA});
}

void ThreadBatchArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"K", "encoding", "threads"});
  for (int64_t threads : {1, 2}) {
    for (int64_t k : {16, 64, 256}) b->Args({k, pong::v1::FRAME_ENCODING_PACKED_BITS, threads});
  }
}

void EncodingArgs(benchmark::internal::Benchmark* b) {
  b->ArgNames({"encoding", "noise_per_mille"});
  for (int64_t encoding :
       {pong::v1::FRAME_ENCODING_PACKED_BITS, pong::v1::FRAME_ENCODING_ROW_RUNS}) {
    for (int64_t noise : {0, 10}) b->Args({encoding, noise});
  }
}

BENCHMARK(BM_ServiceStepNoTransport)->ArgName("metrics")->Arg(0)->Arg(1);
BENCHMARK(BM_ServiceStepReplyNoTransport)
    ->ArgName("encoding")
    ->Arg(pong::v1::FRAME_ENCODING_PACKED_BITS)
    ->Arg(pong::v1::FRAME_ENCODING_ROW_RUNS)
    ->Arg(pong::v1::FRAME_ENCODING_ROW_DELTA);
BENCHMARK(BM_StepInproc)->UseRealTime();
BENCHMARK(BM_StepTcpLoopback)->UseRealTime();
BENCHMARK(BM_ServiceBatchNoTransport)->Apply(ServiceBatchArgs);
BENCHMARK(BM_RunBatchInproc)->Apply(BatchArgs)->UseRealTime();
BENCHMARK(BM_RunBatchTcpLoopback)->Apply(BatchArgs)->UseRealTime();
BENCHMARK(BM_StepTcpLoopbackThreads)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime();
BENCHMARK(BM_RunBatchTcpLoopbackThreads)->Apply(ThreadBatchArgs)->UseRealTime();
BENCHMARK(BM_EncodeFrame)->Apply(EncodingArgs);
BENCHMARK(BM_DecodeFrame)->Apply(EncodingArgs);
BENCHMARK(BM_EncodeWorldFrames)
    ->ArgNames({"encoding", "noise_per_mille"})
    ->Args({pong::v1::FRAME_ENCODING_ROW_RUNS, 0})
    ->Args({pong::v1::FRAME_ENCODING_ROW_DELTA, 0})
    ->Args({pong::v1::FRAME_ENCODING_ROW_RUNS, 10})
    ->Args({pong::v1::FRAME_ENCODING_ROW_DELTA, 10});
BENCHMARK(BM_TakeRowRunsFrame)->ArgName("noise_per_mille")->Arg(0)->Arg(10);

}  // namespace

BENCHMARK_MAIN();
