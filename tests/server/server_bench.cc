// Round-trip cost of one Step through the whole stack: client encode -> ZeroMQ -> server decode
// -> world step + render -> encode -> ZeroMQ -> client decode. Over inproc (the embedded
// server of bootstrap-agent) and TCP loopback (a separate pong-server), plus the service
// alone (no transport) to show what the sockets cost.

#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>
#include <zmq.hpp>

#include "client/client.h"
#include "server/server.h"

namespace {

// An in-process server on its own thread.
class LocalServer {
 public:
  explicit LocalServer(const std::string& bind) {
    pong::server::ServerOptions options;
    options.bind = bind;
    options.stream.clear();
    server_ = std::move(pong::server::Server::Create(context_, options)).value();
    thread_ = std::thread([this] { server_->Run(stop_); });
  }
  ~LocalServer() {
    stop_ = true;
    thread_.join();
  }
  zmq::context_t& context() { return context_; }
  const std::string& endpoint() const { return server_->endpoint(); }

 private:
  zmq::context_t context_{1};
  std::unique_ptr<pong::server::Server> server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

void StepLoop(benchmark::State& state, const std::string& bind) {
  LocalServer server(bind);
  pong::client::ClientOptions options;
  options.context = &server.context();
  auto client = std::move(pong::client::Client::Connect(server.endpoint(), options)).value();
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

void BM_StepInproc(benchmark::State& state) { StepLoop(state, "inproc://bench"); }
void BM_StepTcpLoopback(benchmark::State& state) { StepLoop(state, "tcp://127.0.0.1:*"); }

void BM_ServiceStepNoTransport(benchmark::State& state) {
  pong::server::WorldService service({}, nullptr);
  pong::v1::Request request;
  pong::v1::Response response;
  request.mutable_create_world()->set_seed(1);
  service.Handle(request, pong::server::Clock::now(), response);
  const uint64_t id = response.create_world().spec().world_id();
  pong::v1::Request reset;
  reset.mutable_reset()->set_world_id(id);
  service.Handle(reset, pong::server::Clock::now(), response);
  pong::v1::Request step;
  step.mutable_step()->set_world_id(id);
  std::string bytes;
  int i = 0;
  for (auto _ : state) {
    step.mutable_step()->set_action(static_cast<pong::v1::Action>(1 + i++ % 3));
    step.SerializeToString(&bytes);
    service.HandleBytes(bytes.data(), bytes.size(), pong::server::Clock::now(), response);
    if (response.observation().terminated() || response.observation().truncated()) {
      service.Handle(reset, pong::server::Clock::now(), response);
    }
    benchmark::DoNotOptimize(response);
  }
}

BENCHMARK(BM_ServiceStepNoTransport);
BENCHMARK(BM_StepInproc)->UseRealTime();
BENCHMARK(BM_StepTcpLoopback)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
