#include "server/job.h"

#include <utility>

namespace pong::server {

void AnswerJob(WorldService& service, Job& job) {
  if (job.parsed) {
    service.CountRequest(job.response);
    service.Handle(job.request, job.now, job.caller, job.response);
  } else {
    service.HandleBytes(job.bytes.data(), job.bytes.size(), job.now, job.caller, job.response);
  }
}

bool RunJobPart(WorldService& service, Job& job, int shard) {
  if (job.batch) {
    service.RunBatchShard(job.request, shard, job.now, job.caller, job.response);
  } else {
    AnswerJob(service, job);
  }
  if (job.parts.fetch_sub(1, std::memory_order_acq_rel) != 1) return false;
  if (job.batch) service.FinishBatch(job.request, shard, job.now, job.response);
  job.reply_size = job.response.ByteSizeLong();
  return true;
}

std::unique_ptr<Job> JobPool::Take() {
  if (spare_.empty()) return std::make_unique<Job>();
  std::unique_ptr<Job> job = std::move(spare_.back());
  spare_.pop_back();
  spare_bytes_ -= HeldBytes(*job);
  return job;
}

size_t JobPool::HeldBytes(const Job& job) {
  return job.bytes.capacity() + (job.response.has_batch() ? job.reply_size : 0);
}

void JobPool::Recycle(std::unique_ptr<Job> job) {
  if (!job->response.has_batch()) job->response.Clear();
  const size_t held = HeldBytes(*job);
  if (spare_.size() >= kSpareJobs || spare_bytes_ + held > kSpareJobBytes) return;
  spare_bytes_ += held;
  spare_.push_back(std::move(job));
}

}  // namespace pong::server
