#pragma once

// ReplyQueues: each client's replies on their way out of the request socket, in request
// order. A reply goes straight to ZeroMQ when the client has nothing queued and its pipe takes
// it; otherwise it queues behind the client's earlier replies (and behind the jobs of its
// requests still being served) and is offered again until the pipe takes it, or dropped (and
// counted) when the client is gone. The transport's thread only.
//
// Replies and refusals are bounded apart: replies by max_pipelined_requests and
// max_queued_bytes (beyond them requests are refused), refusals by max_queued_bytes of their
// own (beyond it requests are dropped unanswered, counted in ListWorlds' dropped), so a client
// that sends forever without reading cannot grow the server's memory without bound. Requests
// still being served count as replies.

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server/job.h"
#include "server/world_service.h"

namespace zmq {
class message_t;
class socket_t;
}  // namespace zmq

namespace pong::server {

// Hashes routing ids as string views, so a reply's identity is looked up without a copy.
struct IdentityHash {
  using is_transparent = void;
  size_t operator()(std::string_view id) const { return std::hash<std::string_view>{}(id); }
};

// A reply queued for one client: sent, or to be sent when its pipe takes it, in order. A
// job's reply is its payload once the job is done; until then nothing behind it leaves.
struct QueuedReply {
  bool req_style;  // a REQ client: an empty delimiter frame goes before the payload
  bool refusal;    // a RESOURCE_EXHAUSTED answer to a request over the pipelining limit
  std::string payload;
  std::unique_ptr<Job> job;
  bool ready() const { return job == nullptr || job->state == Job::State::kDone; }
  const std::string& bytes() const { return job == nullptr ? payload : job->payload; }
};

// The replies queued for one client, oldest first, and what they count against its limits.
struct Backlog {
  std::deque<QueuedReply> replies;
  size_t answers = 0;  // replies that are not refusals
  uint64_t bytes = 0;  // of those replies, and of the requests waiting to be served
  uint64_t refusal_bytes = 0;
  size_t waiting = 0;  // jobs not yet dispatched
  size_t running = 0;  // jobs on the shard threads
  size_t stale = 0;    // the first replies, queued for a connection that closed: dropped
};

class ReplyQueues {
 public:
  // `router` (the request socket), `service` (counts dropped replies) and `jobs` (takes the
  // jobs whose replies left) are borrowed and outlive the queues.
  ReplyQueues(zmq::socket_t& router, WorldService& service, JobPool& jobs)
      : router_(router), service_(service), jobs_(jobs) {}

  // No client has anything queued.
  bool empty() const { return backlogs_.empty(); }
  // Some client has a reply ready that its full pipe did not take yet.
  bool AnyReady() const;
  // The backlog of `identity`, or null when it has nothing queued.
  const Backlog* Find(std::string_view identity) const;
  // The backlog of `identity`, made when it has none.
  Backlog& Open(std::string_view identity);

  // Sends `response` to `identity` (a REQ client's when `req_style`), or queues it behind that
  // client's earlier replies when its pipe is full. `refusal`: it refuses a pipelined request.
  void Send(std::string_view identity, bool req_style, const pong::v1::Response& response,
            bool refusal = false);
  // Sends what the backlog of `identity` has ready, in order, up to its first unfinished job;
  // forgets the backlog once it is empty.
  void Flush(std::string_view identity);
  // Flush for every client.
  void FlushAll();
  // Drops (and counts) what is queued for `identity`, whose connection closed. Jobs still
  // being served are kept (their replies are dropped once done) so that the shard threads
  // never serve a freed job.
  void Drop(std::string_view identity);

 private:
  using Map = std::unordered_map<std::string, Backlog, IdentityHash, std::equal_to<>>;
  // What became of a reply offered to the request socket.
  enum class SendResult { kSent, kPipeFull, kClientGone };
  // Sends one reply without blocking.
  SendResult TrySend(std::string_view identity, bool req_style, zmq::message_t& payload);
  void Flush(const std::string& identity, Backlog& backlog);

  zmq::socket_t& router_;
  WorldService& service_;
  JobPool& jobs_;
  // Keyed by the client's routing identity; only clients with replies queued (or requests
  // being served) have an entry.
  Map backlogs_;
  std::string out_;  // reused: a reply's bytes on their way into a backlog
};

}  // namespace pong::server
