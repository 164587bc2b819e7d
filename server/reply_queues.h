#pragma once

// ReplyQueues: each client's replies on their way out of the request socket, in request
// order. A reply goes straight to ZeroMQ when the client has nothing queued and its pipe takes
// it; otherwise it queues behind the client's earlier replies (and behind the jobs of its
// requests still being served) and is offered again until the pipe takes it, or dropped (and
// counted) when the client is gone. The transport's thread only.
//
// What a client does not read is bounded in bytes wherever it waits: in these queues, and in
// ZeroMQ, which holds up to ZMQ_SNDHWM messages of any size per connection. Every reply handed
// to ZeroMQ is a message whose bytes the queues own and count (WireAccount) until ZeroMQ frees
// it, once written to the connection or dropped with it. Replies and refusals are bounded
// apart: a request is executed only while its client has fewer than max_pipelined_requests
// replies and less than max_queued_bytes of them here and in ZeroMQ, and while all clients
// together have less than max_total_queued_bytes; otherwise it is refused. Refusals are bounded
// by max_queued_bytes per client and max_total_queued_bytes in all, beyond which requests are
// dropped unanswered (counted in ListWorlds' dropped). A request served by the shard threads
// counts from its arrival until it is done as the most bytes its reply can take
// (WorldService::ReplyBound, reserved), and as its request bytes while it waits; once done,
// as its reply. So the bound is the same whatever the thread count.

#include <atomic>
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
// job's reply is its response once the job is done; until then nothing behind it leaves.
struct QueuedReply {
  bool req_style;  // a REQ client: an empty delimiter frame goes before the payload
  bool refusal;    // a RESOURCE_EXHAUSTED answer to a request over the pipelining limit
  std::string payload;
  std::unique_ptr<Job> job;
  bool ready() const { return job == nullptr || job->state == Job::State::kDone; }
  // Its serialized bytes, once ready.
  size_t size() const { return job == nullptr ? payload.size() : job->reply_size; }
  // Writes its size() bytes to `out`, once ready.
  void Write(char* out) const;
};

// The replies queued for one client, oldest first, and what they count against its limits.
// `bytes` and `refusal_bytes` change through ReplyQueues::Charge and Credit, which keep the
// totals of all clients.
struct Backlog {
  std::deque<QueuedReply> replies;
  size_t answers = 0;  // replies that are not refusals
  uint64_t bytes = 0;  // of those replies, and of the requests waiting to be served
  uint64_t refusal_bytes = 0;
  uint64_t reserved = 0;  // the most bytes the replies of its jobs not done yet can take
  size_t waiting = 0;     // jobs not yet dispatched
  size_t running = 0;     // jobs on the shard threads
  size_t stale = 0;       // the first replies, queued for a connection that closed: dropped
};

// The bytes of replies handed to ZeroMQ that it has not freed yet (in a connection's pipe, or
// being written), for one client and for the whole server. ZeroMQ frees a message on its I/O
// thread, hence atomics. An account lives until the queues forgot it and the last message it
// counts is freed: whichever drops the last reference deletes it.
struct WireAccount {
  std::atomic<uint64_t> bytes{0};
  std::atomic<uint32_t> refs{1};  // the queues' one, and one per message in ZeroMQ
  std::shared_ptr<std::atomic<uint64_t>> total;
};

// What a request may do, given what its client and the server hold unread.
enum class Admission { kServe, kRefuse, kDrop };

class ReplyQueues {
 public:
  // `router` (the request socket), `service` (counts dropped replies) and `jobs` (takes the
  // jobs whose replies left) are borrowed and outlive the queues.
  ReplyQueues(zmq::socket_t& router, WorldService& service, JobPool& jobs);
  // Forgets the accounts; ZeroMQ may free their last messages later, on its I/O thread.
  ~ReplyQueues();
  ReplyQueues(const ReplyQueues&) = delete;
  ReplyQueues& operator=(const ReplyQueues&) = delete;

  // No client has anything queued.
  bool empty() const { return backlogs_.empty(); }
  // Some client has a reply ready that its full pipe did not take yet.
  bool AnyReady() const;
  // The backlog of `identity`, or null when it has nothing queued.
  const Backlog* Find(std::string_view identity) const;
  // The backlog of `identity`, made when it has none.
  Backlog& Open(std::string_view identity);

  // Whether a request of `identity` is served, refused or dropped (ReplyQueues, above). On
  // kRefuse, `replies` and `bytes` say what its client holds unread.
  Admission Admit(std::string_view identity, size_t& replies, uint64_t& bytes) const;
  // The messages of `identity` that ZeroMQ holds.
  uint32_t MessagesInZmq(std::string_view identity) const;
  // What `identity` holds unread, here and in ZeroMQ.
  uint64_t ClientBytes(std::string_view identity, const Backlog& backlog) const;
  // What all clients hold unread: replies queued here (a job not done yet as its reservation)
  // and in ZeroMQ (replies and refusals). What the limits count; a gauge may read it.
  uint64_t total_bytes() const {
    return queued_bytes_ + reserved_ + wire_total_->load(std::memory_order_relaxed);
  }
  // Of total_bytes, the reservations of jobs not done yet.
  uint64_t reserved_bytes() const { return reserved_; }
  // Refusals queued here (not in total_bytes).
  uint64_t total_refusal_bytes() const { return refusal_bytes_; }
  // Counts `n` more or fewer bytes in `backlog` (and in the totals).
  void Charge(Backlog& backlog, uint64_t n) {
    backlog.bytes += n;
    queued_bytes_ += n;
  }
  void Credit(Backlog& backlog, uint64_t n) {
    backlog.bytes -= n;
    queued_bytes_ -= n;
  }
  // Counts a job of `backlog` whose reply can take at most `bound` bytes as not done, or done.
  void Reserve(Backlog& backlog, uint64_t bound) {
    backlog.reserved += bound;
    reserved_ += bound;
  }
  void Unreserve(Backlog& backlog, uint64_t bound) {
    backlog.reserved -= bound;
    reserved_ -= bound;
  }
  // Forgets the accounts of clients that have nothing in ZeroMQ any more.
  void ForgetIdle();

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
  using Accounts = std::unordered_map<std::string, WireAccount*, IdentityHash, std::equal_to<>>;
  // What became of a reply offered to the request socket.
  enum class SendResult { kSent, kPipeFull, kClientGone };
  // Sends one reply without blocking.
  SendResult TrySend(std::string_view identity, bool req_style, zmq::message_t& payload);
  // The account of `identity`, made when it has none.
  WireAccount& AccountOf(std::string_view identity);
  // A message of `size` bytes counted in `account` until ZeroMQ frees it; `data` of it.
  static zmq::message_t Counted(WireAccount& account, size_t size, char*& data);
  void Flush(const std::string& identity, Backlog& backlog);

  zmq::socket_t& router_;
  WorldService& service_;
  JobPool& jobs_;
  // Keyed by the client's routing identity; only clients with replies queued (or requests
  // being served) have an entry.
  Map backlogs_;
  // Keyed by routing identity; only clients that had replies in ZeroMQ lately have one.
  Accounts accounts_;
  std::shared_ptr<std::atomic<uint64_t>> wire_total_;
  uint64_t queued_bytes_ = 0;   // the backlogs' bytes
  uint64_t refusal_bytes_ = 0;  // the backlogs' refusal bytes
  uint64_t reserved_ = 0;       // the backlogs' reservations
  std::string out_;             // reused: a reply's bytes on their way into a backlog
};

}  // namespace pong::server
