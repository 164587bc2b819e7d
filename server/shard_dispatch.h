#pragma once

// ShardDispatch: how the transport's thread of a server with threads N > 1 hands requests to
// the shard threads (server/shard_thread.h) and takes their completions back, keeping each
// client's replies in request order (server/reply_queues.h). A request on shard 0 or on no
// world, with nothing of its client queued, is served at once on the transport's thread, as
// with one thread. Any other becomes a Job: its parts run on their shards' threads (a Batch on
// each of its shards at once), and a request on no world (Handshake, CreateWorld, ListWorlds)
// waits until its client's earlier requests are done, so that it sees their effects, and the
// requests after it wait for it. From its arrival until it is done, a job counts in its
// client's queued bytes as the most bytes its reply can take (WorldService::ReplyBound), so
// that requests admitted to the shard threads are bounded in bytes as with one thread. The
// transport's thread only.

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "server/job.h"
#include "server/reply_queues.h"
#include "server/shard_thread.h"
#include "server/world_service.h"

namespace pong::server {

class ShardDispatch {
 public:
  // Starts the threads of shards 1..service.shards()-1 (none with one shard). `service` and
  // `queues` are borrowed and outlive the dispatch.
  ShardDispatch(WorldService& service, ReplyQueues& queues, JobPool& jobs);
  // Stops the shard threads first: they may still be serving jobs that the queues own.
  ~ShardDispatch();
  ShardDispatch(const ShardDispatch&) = delete;
  ShardDispatch& operator=(const ShardDispatch&) = delete;

  // There are shard threads (threads > 1).
  bool sharded() const { return !threads_.empty(); }
  // Whether a request from `identity` may be served here at once, as with one thread: it
  // parses, is on shard 0 or on no world, is no Batch, and its client has nothing queued or
  // running. Then `routed()` holds it parsed.
  bool ServesHere(std::string_view identity, const void* payload, size_t size);
  const pong::v1::Request& routed() const { return routed_; }
  // Wakes the shard thread of the real-time world `reply` created for `request`, so that it
  // schedules its ticks.
  void WakeForRealTime(const pong::v1::Request& request, const pong::v1::Response& reply);

  // Queues the request `payload` of `identity` as a job of its client and serves it, now or
  // once the client's earlier requests allow; sends what that completes.
  void Serve(std::string_view identity, bool req_style, const Caller& caller, Clock::time_point now,
             const void* payload, size_t size);
  // Takes the jobs the shard threads finished, dispatches what they unblock and sends what
  // they complete.
  void TakeCompletions();
  // Readable while the shard threads have finished jobs to take.
  int completions_fd() const { return completions_.fd(); }
  // Jobs whose completion the shard threads will report.
  size_t outstanding() const { return outstanding_; }
  // Jobs and job parts served by the transport's thread (shard 0) or by shard `shard`'s
  // thread, for the log.
  uint64_t served(int shard) const;

 private:
  // Starts serving `job`: its parts on shard 0 and on no shard here, the others on their
  // threads. True when it finished here.
  bool Dispatch(Job& job);
  // Dispatches `job` of `backlog` and counts it done or running.
  void Start(Backlog& backlog, Job& job);
  // Counts `job` of `backlog` done: its reply replaces its reservation.
  void Done(Backlog& backlog, Job& job);
  // Dispatches the waiting jobs of `backlog` that may run now, in order.
  void DispatchWaiting(Backlog& backlog);
  // A job of `backlog` finished.
  void Finished(Backlog& backlog, Job& job);

  WorldService& service_;
  ReplyQueues& queues_;
  JobPool& jobs_;
  Completions completions_;
  std::vector<std::unique_ptr<ShardThread>> threads_;  // shard i + 1
  std::vector<Job*> finished_;                         // reused by TakeCompletions
  pong::v1::Request routed_;                           // reused: the request ServesHere parsed
  uint64_t served_here_ = 0;
  size_t outstanding_ = 0;
};

}  // namespace pong::server
