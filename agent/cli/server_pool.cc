#include "agent/cli/server_pool.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <thread>
#include <zmq.hpp>

#include "server/server.h"

namespace bootstrap::cli {

struct ServerPool::Impl {
  std::vector<std::string> endpoints;
  int timeout_ms = 5000;
  // The embedded server, when no endpoint was given: its context is shared with the clients
  // (inproc:// needs one context), its loop runs on `thread` until `stop`.
  std::unique_ptr<zmq::context_t> context;
  std::unique_ptr<pong::server::Server> server;
  std::atomic<bool> stop{false};
  std::thread thread;

  ~Impl() {
    stop.store(true);
    if (thread.joinable()) thread.join();
  }
};

ServerPool::ServerPool(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ServerPool::ServerPool(ServerPool&&) noexcept = default;
ServerPool& ServerPool::operator=(ServerPool&&) noexcept = default;
ServerPool::~ServerPool() = default;

p2p::Result<ServerPool> ServerPool::Open(const std::vector<std::string>& servers, int timeout_ms) {
  auto impl = std::make_unique<Impl>();
  impl->timeout_ms = timeout_ms;
  if (!servers.empty()) {
    impl->endpoints = servers;
    return ServerPool(std::move(impl));
  }
  static std::atomic<int> counter{0};
  impl->context = std::make_unique<zmq::context_t>(1);
  pong::server::ServerOptions options;
  options.bind = fmt::format("inproc://pong-embedded-{}", counter++);
  options.stream.clear();
  options.service.server_name = "pong-server (embedded)";
  options.service.idle_timeout = std::chrono::milliseconds(0);
  auto server = pong::server::Server::Create(*impl->context, options);
  if (!server.ok()) return server.status();
  impl->server = std::move(server).value();
  impl->endpoints = {impl->server->endpoint()};
  impl->thread = std::thread([raw = impl.get()] { raw->server->Run(raw->stop); });
  return ServerPool(std::move(impl));
}

size_t ServerPool::size() const { return impl_->endpoints.size(); }

const std::string& ServerPool::endpoint(size_t i) const { return impl_->endpoints.at(i); }

p2p::Result<pong::client::Client> ServerPool::Connect(size_t i,
                                                      const std::string& client_name) const {
  pong::client::ClientOptions options;
  options.timeout_ms = impl_->timeout_ms;
  options.context = impl_->context.get();
  options.client_name = client_name;
  return pong::client::Client::Connect(impl_->endpoints.at(i), options);
}

}  // namespace bootstrap::cli
