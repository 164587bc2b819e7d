#include "server/shard_thread.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <system_error>

namespace pong::server {
namespace {

// The longest a shard thread sleeps with nothing to do: it checks its reaping this often.
constexpr auto kLongestSleep = std::chrono::milliseconds(100);

int MakeEventFd() {
  const int fd = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "eventfd");
  return fd;
}

}  // namespace

Completions::Completions() : fd_(MakeEventFd()) {}
Completions::~Completions() { close(fd_); }

void Completions::Push(Job* job) {
  {
    const p2p::MutexLock lock(mutex_);
    jobs_.push_back(job);
  }
  const uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = write(fd_, &one, sizeof(one));
}

void Completions::Take(std::vector<Job*>& out) {
  uint64_t count;
  [[maybe_unused]] const ssize_t n = read(fd_, &count, sizeof(count));
  const p2p::MutexLock lock(mutex_);
  out.swap(jobs_);
  jobs_.clear();
}

ShardThread::ShardThread(int shard, WorldService& service, Completions& completions)
    : shard_(shard), service_(service), completions_(completions), thread_([this] { Run(); }) {}

ShardThread::~ShardThread() {
  {
    const p2p::MutexLock lock(mutex_);
    stop_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void ShardThread::Post(Job* job) {
  {
    const p2p::MutexLock lock(mutex_);
    queue_.push_back(job);
  }
  wake_.notify_one();
}

void ShardThread::Run() {
  service_.NoteThread(shard_);
  auto next_tick = Clock::time_point::max();
  auto next_reap = Clock::now() + std::chrono::seconds(1);
  std::vector<Job*> batch;
  while (true) {
    {
      p2p::MutexLock lock(mutex_);
      const auto deadline = std::min({next_tick, next_reap, Clock::now() + kLongestSleep});
      while (!stop_ && queue_.empty()) {
        if (!lock.WaitUntil(wake_, deadline)) break;
      }
      if (stop_) return;
      batch.swap(queue_);
    }
    for (Job* job : batch) {
      if (job == nullptr) continue;
      served_.fetch_add(1, std::memory_order_relaxed);
      if (RunJobPart(service_, *job, shard_)) completions_.Push(job);
    }
    batch.clear();
    const auto now = Clock::now();
    next_tick = service_.TickShard(shard_, now);
    if (now >= next_reap) {
      service_.ReapIdleShard(shard_, now);
      next_reap = now + std::chrono::seconds(1);
    }
  }
}

}  // namespace pong::server
