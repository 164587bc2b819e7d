#pragma once

// StatsLog: the server's running totals in its log, at info, every kEvery (when anything was
// served since the last line) and once at shutdown. The transport's thread only.

#include <chrono>
#include <cstdint>

#include "server/shard_dispatch.h"
#include "server/world_service.h"

namespace pong::server {

class StatsLog {
 public:
  static constexpr auto kEvery = std::chrono::seconds(30);

  // `service` and `dispatch` are borrowed and outlive the log.
  StatsLog(const WorldService& service, const ShardDispatch& dispatch, Clock::time_point now)
      : service_(service), dispatch_(dispatch), next_(now + kEvery) {}

  // Logs the totals when the next line is due at `now` and requests came since the last.
  void MaybeLog(Clock::time_point now);
  // The last line: what the server did in all.
  void LogShutdown() const;

 private:
  const WorldService& service_;
  const ShardDispatch& dispatch_;
  Clock::time_point next_;
  uint64_t last_requests_ = 0;
};

}  // namespace pong::server
