// Round-trip cost of one Step through the whole stack: client encode -> ZeroMQ -> server decode
// -> world step + render -> encode -> ZeroMQ -> client decode. Over inproc (the embedded
// server of bootstrap-agent) and TCP loopback (a server thread on a TCP port), plus the
// service alone (no transport) to show what the sockets cost.

#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>

#include "client/client.h"
#include "client/zmq_context.h"
#include "server/embedded_server.h"
#include "server/server.h"

namespace {

// A server on a thread of this process bound at a TCP endpoint, in the client's context (one
// I/O thread for both sides, like the embedded server).
class TcpServerThread {
 public:
  explicit TcpServerThread(const pong::client::Context& context) : context_(context) {
    pong::server::ServerOptions options;
    options.bind = "tcp://127.0.0.1:*";
    options.stream.clear();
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

void BM_ServiceStepNoTransport(benchmark::State& state) {
  pong::server::WorldService service({}, nullptr);
  const pong::server::Caller caller{.client = "connection:bench"};
  pong::v1::Request request;
  pong::v1::Response response;
  request.mutable_create_world()->set_seed(1);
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
    if (response.observation().terminated() || response.observation().truncated()) {
      service.Handle(reset, pong::server::Clock::now(), caller, response);
    }
    benchmark::DoNotOptimize(response);
  }
}

BENCHMARK(BM_ServiceStepNoTransport);
BENCHMARK(BM_StepInproc)->UseRealTime();
BENCHMARK(BM_StepTcpLoopback)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
