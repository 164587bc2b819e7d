// p2p::Mutex and MutexLock: mutual exclusion, waits that see what another thread wrote under
// the lock, and a deadline that ends a wait nobody answers.
#include "common/mutex.h"

#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <thread>
#include <vector>

namespace p2p {
namespace {

// The header's example: a queue whose Pop waits for a Push.
class Queue {
 public:
  void Push(int item) EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    items_.push_back(item);
    wake_.notify_one();
  }
  int Pop() EXCLUDES(mutex_) {
    MutexLock lock(mutex_);
    while (items_.empty()) lock.Wait(wake_);
    const int item = items_.front();
    items_.pop_front();
    return item;
  }

 private:
  Mutex mutex_;
  std::condition_variable wake_;
  std::deque<int> items_ GUARDED_BY(mutex_);
};

TEST(Mutex, ExcludesConcurrentIncrements) {
  Mutex mutex;
  long count = 0;
  std::vector<std::thread> threads;
  threads.reserve(4);
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 100000; ++i) {
        MutexLock lock(mutex);
        ++count;
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(count, 400000);
}

TEST(MutexLock, WaitSeesItemsPushedByAnotherThreadInOrder) {
  Queue queue;
  std::thread producer([&] {
    for (int i = 0; i < 1000; ++i) queue.Push(i);
  });
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(queue.Pop(), i);
  producer.join();
}

TEST(MutexLock, WaitUntilReturnsFalseAtItsDeadline) {
  Mutex mutex;
  std::condition_variable wake;
  MutexLock lock(mutex);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(20);
  while (lock.WaitUntil(wake, deadline)) {  // a spurious wake-up returns true: wait again
  }
  EXPECT_GE(std::chrono::steady_clock::now(), deadline);
}

TEST(MutexLock, AWaitNotifiedBeforeItsDeadlineDoesNotReportATimeout) {
  Mutex mutex;
  std::condition_variable wake;
  bool ready = false;
  bool timed_out = false;
  std::thread waiter([&] {
    MutexLock lock(mutex);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
    while (!ready && !timed_out) timed_out = !lock.WaitUntil(wake, deadline);
  });
  {
    MutexLock lock(mutex);
    ready = true;
    wake.notify_one();
  }
  waiter.join();
  EXPECT_FALSE(timed_out);
}

}  // namespace
}  // namespace p2p
