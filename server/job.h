#pragma once

// Job: a request served by the shard threads (threads > 1), and JobPool, the jobs kept for
// reuse. A job holds its envelope, its bytes and the request parsed from them at arrival to
// route it (the service counts and answers it when the job runs, so that a listing counts
// exactly the requests before it; the bytes answer a request that did not parse, and count in
// its client's queued bytes while it waits), the most bytes its reply can take (reserved in
// its client's queued bytes until it is done), its response, and how far it got. Its state is read
// and written by the transport's thread only; `parts` and the response are shared with the shard
// threads serving it.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pong/v1/pong.pb.h"
#include "server/world_service.h"

namespace pong::server {

struct Job {
  enum class State { kWaiting, kRunning, kDone };
  std::string identity;
  Caller caller;
  Clock::time_point now;
  std::string bytes;
  pong::v1::Request request;
  pong::v1::Response response;
  bool parsed = false;        // `request` holds `bytes` parsed
  bool batch = false;         // a Batch, run shard by shard
  uint64_t mask = 0;          // WorldService::ShardMask (0: on no world, or unparsed)
  uint64_t reply_bound = 0;   // the most bytes its reply can take (WorldService::ReplyBound)
  std::atomic<int> parts{0};  // shards still serving it
  State state = State::kWaiting;
  // The response's serialized size once done (its cached sizes set): the transport's thread
  // serializes it straight into the message it sends, so a queued reply is held once.
  size_t reply_size = 0;
};

// Answers a job's whole request: one parsed on arrival is counted and served as it is, without
// parsing its bytes again; one that did not parse is answered from its bytes (with the error).
void AnswerJob(WorldService& service, Job& job);
// Serves its part of a job on `shard`; true when it was the last part, so the job is done (and
// its response sized, Job::reply_size). Any thread.
bool RunJobPart(WorldService& service, Job& job, int shard);

// Jobs kept for reuse, with their request buffers and a batch reply's results, so that a
// client sending batches costs no fresh allocation per request. The transport's thread only.
class JobPool {
 public:
  std::unique_ptr<Job> Take();
  // Keeps `job` unless the pool holds kSpareJobs jobs or kSpareJobBytes of buffers already; a
  // reply other than a batch's is freed (the next answer would free it).
  void Recycle(std::unique_ptr<Job> job);

 private:
  // The buffers `job` holds: its request's, and its batch reply's (about its size).
  static size_t HeldBytes(const Job& job);

  static constexpr size_t kSpareJobs = 64;
  static constexpr size_t kSpareJobBytes = 16 << 20;
  std::vector<std::unique_ptr<Job>> spare_;
  size_t spare_bytes_ = 0;  // HeldBytes of the spare jobs
};

}  // namespace pong::server
