#include "bench/in_process_server.h"

#include "client/embedding/zmq_context.h"
#include "server/server.h"

namespace pong::bench {

p2p::Result<std::unique_ptr<InProcessServer>> InProcessServer::Start(const client::Context& context,
                                                                     int busy_poll_us) {
  server::ServerOptions options;
  options.busy_poll = std::chrono::microseconds(busy_poll_us);
  options.bind = "inproc://pong-bench-server";
  options.stream.clear();
  auto server = server::Server::Create(context.native().zmq, options);
  if (!server.ok()) return server.status();
  return std::unique_ptr<InProcessServer>(new InProcessServer(context, std::move(*server)));
}

InProcessServer::InProcessServer(client::Context context, std::unique_ptr<server::Server> server)
    : context_(std::move(context)), server_(std::move(server)) {
  thread_ = std::thread([this] { server_->Run(stop_); });
}

InProcessServer::~InProcessServer() {
  stop_ = true;
  thread_.join();
}

const std::string& InProcessServer::endpoint() const { return server_->endpoint(); }

}  // namespace pong::bench
