#include "server/shard_dispatch.h"

#include <bit>
#include <utility>

namespace pong::server {

ShardDispatch::ShardDispatch(WorldService& service, ReplyQueues& queues, JobPool& jobs)
    : service_(service), queues_(queues), jobs_(jobs) {
  for (int shard = 1; shard < service_.shards(); ++shard) {
    threads_.push_back(std::make_unique<ShardThread>(shard, service_, completions_));
  }
}

ShardDispatch::~ShardDispatch() { threads_.clear(); }

uint64_t ShardDispatch::served(int shard) const {
  return shard == 0 ? served_here_ : threads_[static_cast<size_t>(shard - 1)]->parts_served();
}

bool ShardDispatch::ServesHere(std::string_view identity, const void* payload, size_t size) {
  if (queues_.Find(identity) != nullptr) return false;
  if (size > service_.options().max_message_bytes ||
      !routed_.ParseFromArray(payload, static_cast<int>(size))) {
    return false;
  }
  return routed_.kind_case() != pong::v1::Request::kBatch && service_.ShardMask(routed_) <= 1;
}

void ShardDispatch::WakeForRealTime(const pong::v1::Request& request,
                                    const pong::v1::Response& reply) {
  if (request.kind_case() != pong::v1::Request::kCreateWorld ||
      request.create_world().tick_rate_hz() <= 0 || !reply.has_create_world()) {
    return;
  }
  // A real-time world's shard thread ticks it from now on: wake it to schedule the ticks.
  const int shard = service_.ShardOf(reply.create_world().spec().world_id());
  if (shard > 0) threads_[static_cast<size_t>(shard - 1)]->Post(nullptr);
}

bool ShardDispatch::Dispatch(Job& job) {
  job.state = Job::State::kRunning;
  if (job.batch) {
    // Counted and checked whole here; a batch refused whole, or an empty one, is answered now.
    service_.CountRequest(job.response);
    if (!service_.BeginBatch(job.request, job.caller, job.response) || job.mask == 0) {
      job.reply_size = job.response.ByteSizeLong();
      return true;
    }
  } else if (job.mask <= 1) {
    // On shard 0 or on no shard: served here, now.
    ++served_here_;
    AnswerJob(service_, job);
    job.reply_size = job.response.ByteSizeLong();
    if (job.mask == 0) WakeForRealTime(job.request, job.response);
    return true;
  }
  job.parts.store(std::popcount(job.mask), std::memory_order_relaxed);
  for (uint64_t rest = job.mask & ~uint64_t{1}; rest != 0; rest &= rest - 1) {
    threads_[static_cast<size_t>(std::countr_zero(rest) - 1)]->Post(&job);
  }
  if ((job.mask & 1) != 0) {
    ++served_here_;
    return RunJobPart(service_, job, 0);
  }
  return false;
}

void ShardDispatch::Start(Backlog& backlog, Job& job) {
  if (Dispatch(job)) {
    Done(backlog, job);
  } else {
    ++backlog.running;
    ++outstanding_;
  }
}

void ShardDispatch::Done(Backlog& backlog, Job& job) {
  job.state = Job::State::kDone;
  queues_.Unreserve(backlog, job.reply_bound);
  queues_.Charge(backlog, job.reply_size);
}

void ShardDispatch::Finished(Backlog& backlog, Job& job) {
  --backlog.running;
  Done(backlog, job);
}

void ShardDispatch::DispatchWaiting(Backlog& backlog) {
  for (QueuedReply& slot : backlog.replies) {
    if (backlog.waiting == 0) return;
    if (slot.job == nullptr || slot.job->state != Job::State::kWaiting) continue;
    Job& job = *slot.job;
    // A request on no world waits for the earlier requests to be done.
    if (job.mask == 0 && backlog.running > 0) return;
    --backlog.waiting;
    queues_.Credit(backlog, job.bytes.size());
    Start(backlog, job);
  }
}

void ShardDispatch::Serve(std::string_view identity, bool req_style, const Caller& caller,
                          Clock::time_point now, const void* payload, size_t size) {
  std::unique_ptr<Job> job = jobs_.Take();
  job->identity.assign(identity);
  job->caller = caller;
  job->now = now;
  job->state = Job::State::kWaiting;
  job->bytes.assign(static_cast<const char*>(payload), size);
  // A request that does not parse is on no world: the service answers it when it runs.
  job->parsed = size <= service_.options().max_message_bytes &&
                job->request.ParseFromArray(payload, static_cast<int>(size));
  job->batch = job->parsed && job->request.kind_case() == pong::v1::Request::kBatch;
  job->mask = job->parsed ? service_.ShardMask(job->request) : 0;
  // A request that does not parse is answered with an error.
  job->reply_bound = job->parsed ? service_.ReplyBound(job->request, size) : kReplyOverheadBytes;
  Backlog& backlog = queues_.Open(identity);
  ++backlog.answers;
  // Until it is done, the job counts as the most its reply can take.
  queues_.Reserve(backlog, job->reply_bound);
  if (backlog.waiting > 0 || (job->mask == 0 && backlog.running > 0)) {
    ++backlog.waiting;
    queues_.Charge(backlog, job->bytes.size());
  } else {
    Start(backlog, *job);
  }
  backlog.replies.push_back(QueuedReply{req_style, false, {}, std::move(job)});
  queues_.Flush(identity);
}

void ShardDispatch::TakeCompletions() {
  completions_.Take(finished_);
  for (Job* job : finished_) {
    --outstanding_;
    Backlog& backlog = queues_.Open(job->identity);
    Finished(backlog, *job);
    DispatchWaiting(backlog);
    queues_.Flush(job->identity);
  }
  finished_.clear();
}

}  // namespace pong::server
