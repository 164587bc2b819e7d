#include "embedded/embedded_server.h"

#include <fmt/format.h>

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
// thread of the process, behind one lock. Real-time worlds are ticked
// on the clock by a thread of its own, as the socket server's loop does, started with the
// first such world; lock-step clients never have one.
class SharedService final : public client::InProcessService {
 public:
  explicit SharedService(const ServiceOptions& options) : service_(options, nullptr) {
    caller_.may_list_all = true;  // a plain server: every client may list every world
  }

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
    const p2p::MutexLock lock(mutex_);
    const auto& limits = service_.options();
    if (queued_replies >= limits.max_pipelined_requests ||
        queued_bytes >= limits.max_queued_bytes) {
      // An embedded server queues nothing beyond its connections' own replies.
      service_.RefusePipelined(request, size, queued_replies, queued_bytes, queued_bytes, response);
      return;
    }
    // As the socket server names a plain caller by its connection (routing id).
    caller_.client.assign("connection:").append(connection);
    service_.HandleMessage(request, size, Clock::now(), caller_, response);
    // While real-time worlds are open the ticker reschedules after every request, which may
    // have reset or closed one; lock-step worlds never wake it.
    const bool created_realtime =
        response.has_create_world() && response.create_world().spec().tick_rate_hz() > 0;
    if (created_realtime && !ticker_.joinable()) {
      ticker_ = std::thread([this] { RunTicker(); });
    } else if (realtime_ || created_realtime) {
      woken_ = true;
      wake_.notify_one();
    }
  }

 private:
  void RunTicker() EXCLUDES(mutex_) {
    p2p::MutexLock lock(mutex_);
    while (!stop_) {
      const Clock::time_point next = service_.Tick(Clock::now());
      realtime_ = next != Clock::time_point::max();
      woken_ = false;
      while (!stop_ && !woken_) {
        if (!realtime_) {
          lock.Wait(wake_);
        } else if (!lock.WaitUntil(wake_, next)) {
          break;
        }
      }
    }
  }

  p2p::Mutex mutex_;
  // The service is thread-safe; the lock makes a request and the ticker's decisions one step.
  WorldService service_ GUARDED_BY(mutex_);
  Caller caller_ GUARDED_BY(mutex_);  // reused: the caller of the request being handled
  // Real-time worlds are open: the ticker waits for their next tick.
  bool realtime_ GUARDED_BY(mutex_) = false;
  bool woken_ GUARDED_BY(mutex_) = false;
  bool stop_ GUARDED_BY(mutex_) = false;
  std::condition_variable wake_;
  // Started with the first real-time world (under the lock), joined by the destructor.
  std::thread ticker_;
};

ServiceOptions EmbeddedServiceOptions(std::string name, bool ground_truth) {
  ServiceOptions options;
  options.server_name = std::move(name);
  options.ground_truth = ground_truth;
  options.idle_timeout = std::chrono::milliseconds(0);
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
