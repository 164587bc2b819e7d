#include "server/stats_log.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <string>

namespace pong::server {

void StatsLog::MaybeLog(Clock::time_point now) {
  if (now < next_) return;
  next_ = now + kEvery;
  const ServiceStats st = service_.stats();
  if (st.requests == last_requests_) return;
  last_requests_ = st.requests;
  std::string per_thread;
  if (service_.shards() > 1) {
    for (int shard = 0; shard < service_.shards(); ++shard) {
      per_thread += fmt::format("{}thread {}: {} served, {} steps", shard == 0 ? "; " : ", ", shard,
                                dispatch_.served(shard), service_.shard_stats(shard).steps);
    }
  }
  spdlog::info(
      "{} worlds open; {} requests, {} steps, {} errors, {} dropped, {} worlds closed after a "
      "disconnect, {} handshakes failed so far{}",
      service_.open_worlds(), st.requests, st.steps, st.errors, st.dropped, st.worlds_disconnected,
      st.handshakes_failed, per_thread);
}

void StatsLog::LogShutdown() const {
  const ServiceStats st = service_.stats();
  spdlog::info("shutting down: {} worlds open, {} requests served, {} steps",
               service_.open_worlds(), st.requests, st.steps);
}

}  // namespace pong::server
