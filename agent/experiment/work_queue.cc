#include "agent/experiment/work_queue.h"

#include <algorithm>
#include <thread>
#include <vector>

namespace bootstrap::experiment {

std::optional<size_t> WorkQueue::Next() {
  if (stop_) return std::nullopt;
  const size_t index = next_++;
  if (index >= size_) return std::nullopt;
  return index;
}

void WorkQueue::Fail(size_t index, p2p::Status status) {
  p2p::MutexLock lock(mutex_);
  if (!first_error_ || index < first_error_->first) first_error_.emplace(index, std::move(status));
  stop_ = true;
}

std::optional<p2p::Status> WorkQueue::first_error() const {
  p2p::MutexLock lock(mutex_);
  if (!first_error_) return std::nullopt;
  return first_error_->second;
}

void RunWorkers(WorkQueue& queue, int jobs, const std::function<void(int, WorkQueue&)>& work) {
  if (queue.size() == 0) return;
  const size_t n = std::min(static_cast<size_t>(std::max(jobs, 1)), queue.size());
  std::vector<std::thread> threads;
  threads.reserve(n);
  for (size_t w = 0; w < n; ++w) threads.emplace_back(work, static_cast<int>(w), std::ref(queue));
  for (auto& t : threads) t.join();
}

}  // namespace bootstrap::experiment
