#pragma once

// ZapHandler: the ZeroMQ authentication handler (ZAP, RFC 27) of a CURVE server. It binds
// inproc://zeromq.zap.01 in the server's context, where libzmq asks it about every CURVE
// handshake on that context's sockets (requests and stream), and admits the clients whose
// public key is authorized, with the key in Z85 as their User-Id (the server's owner of their
// worlds). Others are refused with status 400 and logged, at most a line a second. It answers
// on a thread of its own, so a handshake never waits for the server's request loop.

#include <memory>
#include <set>
#include <string>

#include "pong/common/status.h"

namespace zmq {
class context_t;
}

namespace pong::server {

class ZapHandler {
 public:
  // Binds the ZAP endpoint of `context` (borrowed; outlives the handler) and starts answering.
  // kUnavailable when the endpoint is taken (another handler in the same context).
  static p2p::Result<std::unique_ptr<ZapHandler>> Start(zmq::context_t& context,
                                                        std::set<std::string> authorized_keys);
  ~ZapHandler();  // stops the thread and closes the socket
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;

 private:
  struct Impl;
  explicit ZapHandler(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::server
