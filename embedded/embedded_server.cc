#include "embedded/embedded_server.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <thread>

#include "client/embedding/in_process_service.h"
#include "client/embedding/zmq_context.h"
#include "common/mutex.h"
#include "server/server.h"

namespace pong::server {
namespace {

// The service offered to the clients of a Context: one WorldService shared by every client
// thread of the process, each request served on its caller's thread. The service is
// thread-safe, with a shard per core and each client's worlds in one shard
// (ServiceOptions::place_by_client), so clients on different threads stepping their own worlds
// rarely wait for each other. Real-time worlds are ticked on the clock by a thread of its own,
// as the socket server's loop does, started with the first such world; lock-step clients
// never have one.
class SharedService final : public client::InProcessService {
 public:
  explicit SharedService(const ServiceOptions& options) : service_(options, nullptr) {}

  ~SharedService() override {
    {
      const p2p::MutexLock lock(mutex_);
      stop_ = true;
    }
    wake_.notify_one();
    if (ticker_.joinable()) ticker_.join();
  }

  void Handle(const pong::v1::Request& request, std::string_view connection, size_t queued_replies,
              uint64_t queued_bytes, pong::v1::Response& response) override EXCLUDES(mutex_) {
    // Its serialized size, for the server's limit on a request's bytes.
    const size_t size = request.ByteSizeLong();
    const auto& limits = service_.options();
    if (queued_replies >= limits.max_pipelined_requests ||
        queued_bytes >= limits.max_queued_bytes) {
      // An embedded server queues nothing beyond its connections' own replies.
      service_.RefusePipelined(request, size, queued_replies, queued_bytes, queued_bytes, response);
      return;
    }
    // As the socket server names a plain caller by its connection (routing id); a plain
    // server, so every client may list every world. Reused by the thread's calls.
    thread_local Caller caller;
    caller.may_list_all = true;
    caller.client.assign("connection:").append(connection);
    service_.HandleMessage(request, size, Clock::now(), caller, response);
    // While real-time worlds are open the ticker reschedules after every request, which may
    // have reset or closed one; lock-step worlds never wake it.
    const bool created_realtime =
        response.has_create_world() && response.create_world().spec().tick_rate_hz() > 0;
    if (!created_realtime && !realtime_.load(std::memory_order_acquire)) return;
    const p2p::MutexLock lock(mutex_);
    if (created_realtime && !ticker_.joinable()) {
      ticker_ = std::thread([this] { RunTicker(); });
    } else {
      woken_ = true;
      wake_.notify_one();
    }
  }

 private:
  void RunTicker() EXCLUDES(mutex_) {
    p2p::MutexLock lock(mutex_);
    while (!stop_) {
      const Clock::time_point next = service_.Tick(Clock::now());
      const bool realtime = next != Clock::time_point::max();
      realtime_.store(realtime, std::memory_order_release);
      woken_ = false;
      while (!stop_ && !woken_) {
        if (!realtime) {
          lock.Wait(wake_);
        } else if (!lock.WaitUntil(wake_, next)) {
          break;
        }
      }
    }
  }

  WorldService service_;  // thread-safe
  // The ticker's state: its wake-ups and its stop, behind the lock.
  p2p::Mutex mutex_;
  bool woken_ GUARDED_BY(mutex_) = false;
  bool stop_ GUARDED_BY(mutex_) = false;
  std::condition_variable wake_;
  // Real-time worlds are open: the ticker waits for their next tick, and requests wake it.
  // Set by the ticker; read by requests without the lock.
  std::atomic<bool> realtime_{false};
  // Started with the first real-time world (under the lock), joined by the destructor.
  std::thread ticker_;
};

ServiceOptions EmbeddedServiceOptions(std::string name, bool ground_truth) {
  ServiceOptions options;
  options.server_name = std::move(name);
  options.ground_truth = ground_truth;
  options.idle_timeout = std::chrono::milliseconds(0);
  options.shards = std::clamp(std::thread::hardware_concurrency(), 1u, kMaxShards);
  options.place_by_client = true;
  return options;
}

}  // namespace

struct EmbeddedServer::Impl {
  explicit Impl(client::Context c) : context(std::move(c)) {}
  ~Impl() {
    if (shared != nullptr) context.Withdraw(endpoint);
    stop.store(true);
    if (thread.joinable()) thread.join();
  }

  client::Context context;  // declared first: outlives the server's sockets
  std::string endpoint;
  // kInProcess: the service offered in the context (clients in a call keep it alive until
  // their call returns).
  std::shared_ptr<SharedService> shared;
  // kSocket: the server and its thread.
  std::unique_ptr<Server> server;
  std::atomic<bool> stop{false};
  std::thread thread;
};

EmbeddedServer::EmbeddedServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
EmbeddedServer::EmbeddedServer(EmbeddedServer&&) noexcept = default;
EmbeddedServer& EmbeddedServer::operator=(EmbeddedServer&&) noexcept = default;
EmbeddedServer::~EmbeddedServer() = default;

p2p::Result<EmbeddedServer> EmbeddedServer::Start(client::Context context,
                                                  EmbeddedServerOptions options) {
  static std::atomic<int> counter{0};
  auto impl = std::make_unique<Impl>(std::move(context));
  const std::string endpoint = fmt::format("inproc://pong-embedded-{}", counter++);
  if (options.transport == EmbeddedTransport::kInProcess) {
    auto shared = std::make_shared<SharedService>(
        EmbeddedServiceOptions(std::move(options.name), options.ground_truth));
    if (auto s = impl->context.Offer(endpoint, shared); !s.ok()) return s;
    impl->shared = std::move(shared);
    impl->endpoint = endpoint;
    return EmbeddedServer(std::move(impl));
  }
  ServerOptions server_options;
  server_options.bind = endpoint;
  server_options.stream.clear();
  server_options.service = EmbeddedServiceOptions(std::move(options.name), options.ground_truth);
  auto server = Server::Create(impl->context.native().zmq, server_options);
  if (!server.ok()) return server.status();
  impl->server = std::move(server).value();
  impl->endpoint = impl->server->endpoint();
  impl->thread = std::thread([raw = impl.get()] { raw->server->Run(raw->stop); });
  return EmbeddedServer(std::move(impl));
}

const std::string& EmbeddedServer::endpoint() const { return impl_->endpoint; }
const client::Context& EmbeddedServer::context() const { return impl_->context; }

}  // namespace pong::server
