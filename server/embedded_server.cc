#include "server/embedded_server.h"

#include <fmt/format.h>

#include <atomic>
#include <thread>

#include "client/zmq_context.h"
#include "server/server.h"

namespace pong::server {

struct EmbeddedServer::Impl {
  explicit Impl(client::Context c) : context(std::move(c)) {}
  ~Impl() {
    stop.store(true);
    if (thread.joinable()) thread.join();
  }

  client::Context context;  // declared first: outlives the server's sockets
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
  ServerOptions server_options;
  server_options.bind = fmt::format("inproc://pong-embedded-{}", counter++);
  server_options.stream.clear();
  server_options.service.server_name = std::move(options.name);
  server_options.service.idle_timeout = std::chrono::milliseconds(0);
  auto server = Server::Create(impl->context.native().zmq, server_options);
  if (!server.ok()) return server.status();
  impl->server = std::move(server).value();
  impl->thread = std::thread([raw = impl.get()] { raw->server->Run(raw->stop); });
  return EmbeddedServer(std::move(impl));
}

const std::string& EmbeddedServer::endpoint() const { return impl_->server->endpoint(); }
const client::Context& EmbeddedServer::context() const { return impl_->context; }

}  // namespace pong::server
