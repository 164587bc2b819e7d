#pragma once

// ShardThread: the thread of one shard (shards 1..N-1 of a server with threads N > 1). It
// serves the parts of jobs on its shard in the order they were posted, ticks the shard's
// real-time worlds and reaps its idle ones; each job it finishes goes to Completions, which
// wakes the transport's thread through an eventfd.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <thread>
#include <vector>

#include "common/mutex.h"
#include "server/job.h"
#include "server/world_service.h"

namespace pong::server {

// Jobs finished by the shard threads, for the transport's thread. Thread-safe.
class Completions {
 public:
  // Throws std::system_error when no eventfd can be made.
  Completions();
  ~Completions();
  Completions(const Completions&) = delete;
  Completions& operator=(const Completions&) = delete;

  void Push(Job* job) EXCLUDES(mutex_);
  // The finished jobs, oldest first, swapped into `out` (cleared first); clears the wake-up.
  void Take(std::vector<Job*>& out) EXCLUDES(mutex_);
  // Readable while finished jobs wait.
  int fd() const { return fd_; }

 private:
  const int fd_;
  p2p::Mutex mutex_;
  std::vector<Job*> jobs_ GUARDED_BY(mutex_);
};

class ShardThread {
 public:
  // Starts the thread of `shard`; `service` and `completions` are borrowed and outlive it.
  ShardThread(int shard, WorldService& service, Completions& completions);
  // Stops the thread, after the part it is serving; parts still queued are not served.
  ~ShardThread();
  ShardThread(const ShardThread&) = delete;
  ShardThread& operator=(const ShardThread&) = delete;

  // Queues `job`'s part on this shard; a null job only wakes the thread (to tick a world that
  // just became due).
  void Post(Job* job) EXCLUDES(mutex_);
  // Job parts served so far (any thread; for the log).
  uint64_t parts_served() const { return served_.load(std::memory_order_relaxed); }

 private:
  void Run() EXCLUDES(mutex_);

  const int shard_;
  WorldService& service_;
  Completions& completions_;
  p2p::Mutex mutex_;
  std::condition_variable wake_;
  std::vector<Job*> queue_ GUARDED_BY(mutex_);
  bool stop_ GUARDED_BY(mutex_) = false;
  std::atomic<uint64_t> served_{0};
  std::thread thread_;  // last: starts once the rest is built
};

}  // namespace pong::server
