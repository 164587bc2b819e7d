#pragma once

// StreamSubscriber: the frames a pong-server streams (its PUB socket, default
// tcp://127.0.0.1:5556) for one world or for all of them, as spectators (pong-view) watch.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "pong/client/client.h"
#include "pong/client/context.h"
#include "pong/common/status.h"
#include "pong/v1/pong.pb.h"

namespace pong::client {

class StreamSubscriber {
 public:
  // Subscribes to world `world_id`'s topic ("world/<id>/"), or to every world when it is
  // nullopt, at `stream_endpoint`, in `options.context` (nullopt = a context of its own) and
  // over CURVE with `options`' keys when set (a CURVE server's stream needs them; its name and
  // timeout are unused). kInvalidArgument for an endpoint ZeroMQ rejects or a bad key. The
  // subscription takes a moment to reach the server: frames published before that are not
  // received, and a refused key receives nothing.
  static p2p::Result<StreamSubscriber> Connect(const std::string& stream_endpoint,
                                               std::optional<uint64_t> world_id,
                                               const ClientOptions& options = {});
  StreamSubscriber(StreamSubscriber&&) noexcept;
  StreamSubscriber& operator=(StreamSubscriber&&) noexcept;
  ~StreamSubscriber();

  // The next streamed frame, or nullopt when none arrives within timeout_ms (or a message
  // does not parse). Not thread-safe.
  std::optional<pong::v1::StreamFrame> Next(int timeout_ms);

 private:
  struct Impl;
  explicit StreamSubscriber(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pong::client
