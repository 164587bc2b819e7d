#pragma once

// RunWorkers: a resumable run's pool of worker threads over a list of tasks (the experiment's
// pending units, the survey's pending records). Workers take the tasks in list order, each
// the next not yet taken; a failed task stops the handing out of tasks (those running
// finish), and the run's error is that of the failed task first in list order, so the
// reported error does not depend on which thread got there first. Tasks not handed out stay
// pending: the caller's output directory resumes from them.

#include <atomic>
#include <cstddef>
#include <functional>
#include <optional>
#include <utility>

#include "common/mutex.h"
#include "pong/common/status.h"

namespace bootstrap::experiment {

// The tasks 0 .. size - 1 of one run, shared by its workers. Thread-safe.
class WorkQueue {
 public:
  explicit WorkQueue(size_t size) : size_(size) {}
  WorkQueue(const WorkQueue&) = delete;
  WorkQueue& operator=(const WorkQueue&) = delete;

  // The next task not yet taken; nullopt when every task was taken or a task failed.
  std::optional<size_t> Next();
  // Records that task `index` failed with `status` and stops the handing out. A failure that
  // belongs to no task (a worker that could not connect) is recorded at index 0, so it is
  // reported before any task's.
  void Fail(size_t index, p2p::Status status) EXCLUDES(mutex_);
  // The failure of the task first in list order, nullopt when none failed.
  std::optional<p2p::Status> first_error() const EXCLUDES(mutex_);

  size_t size() const { return size_; }

 private:
  const size_t size_;
  std::atomic<size_t> next_{0};
  std::atomic<bool> stop_{false};
  mutable p2p::Mutex mutex_;
  std::optional<std::pair<size_t, p2p::Status>> first_error_ GUARDED_BY(mutex_);
};

// Runs work(worker, queue) on min(jobs, queue.size()) threads (at least one; none when the
// queue is empty), worker = 0, 1, ..., and waits for them all. Each call takes its tasks with
// queue.Next() until nullopt.
void RunWorkers(WorkQueue& queue, int jobs, const std::function<void(int, WorkQueue&)>& work);

}  // namespace bootstrap::experiment
