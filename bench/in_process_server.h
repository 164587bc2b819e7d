#pragma once

// InProcessServer: the project's server (server::Server, the same code as pong-server) on a
// thread of pong-bench, bound at an inproc:// endpoint of a client Context, with no frame
// stream: the inproc rows' server, as bootstrap-agent's embedded server is.

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include "pong/client/context.h"
#include "pong/common/status.h"

namespace pong::server {
class Server;
}

namespace pong::bench {

class InProcessServer {
 public:
  // Binds inproc://pong-bench-server in `context` with the server's default options (and
  // `busy_poll_us` of busy-poll, 0 = none) and serves on a new thread. kUnavailable when the
  // bind fails.
  static p2p::Result<std::unique_ptr<InProcessServer>> Start(const client::Context& context,
                                                             int busy_poll_us = 0);
  // Stops serving (within 100 ms) and joins the thread.
  ~InProcessServer();
  InProcessServer(const InProcessServer&) = delete;
  InProcessServer& operator=(const InProcessServer&) = delete;

  const std::string& endpoint() const;
  const client::Context& context() const { return context_; }

 private:
  InProcessServer(client::Context context, std::unique_ptr<server::Server> server);

  client::Context context_;
  std::unique_ptr<server::Server> server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace pong::bench
