#pragma once
// Mutex and MutexLock: std::mutex with Clang's thread-safety annotations, so that a build with
// -Wthread-safety (the Clang stage of scripts/sanitize.sh) proves every GUARDED_BY field is
// read and written only under its mutex, and every REQUIRES function is called with it held.
// Under GCC the annotations expand to nothing and the types cost what std::mutex does.
//
//   class Queue {
//     void Push(int item) EXCLUDES(mutex_) {
//       MutexLock lock(mutex_);
//       items_.push_back(item);
//       wake_.notify_one();
//     }
//     int Pop() EXCLUDES(mutex_) {
//       MutexLock lock(mutex_);
//       while (items_.empty()) lock.Wait(wake_);  // the condition is read under the lock
//       ...
//     }
//     Mutex mutex_;
//     std::condition_variable wake_;
//     std::deque<int> items_ GUARDED_BY(mutex_);
//   };
//
// The condition of a wait is written as a loop in the caller, not as a predicate lambda: the
// analysis checks a lambda as a function of its own, which does not hold the lock.
#include <chrono>
#include <condition_variable>
#include <mutex>

#if defined(__clang__)
#define P2P_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define P2P_THREAD_ANNOTATION(x)
#endif

#define CAPABILITY(x) P2P_THREAD_ANNOTATION(capability(x))
#define SCOPED_CAPABILITY P2P_THREAD_ANNOTATION(scoped_lockable)
#define GUARDED_BY(x) P2P_THREAD_ANNOTATION(guarded_by(x))
#define PT_GUARDED_BY(x) P2P_THREAD_ANNOTATION(pt_guarded_by(x))
#define REQUIRES(...) P2P_THREAD_ANNOTATION(requires_capability(__VA_ARGS__))
#define EXCLUDES(...) P2P_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
#define ACQUIRE(...) P2P_THREAD_ANNOTATION(acquire_capability(__VA_ARGS__))
#define RELEASE(...) P2P_THREAD_ANNOTATION(release_capability(__VA_ARGS__))
#define RETURN_CAPABILITY(x) P2P_THREAD_ANNOTATION(lock_returned(x))
#define NO_THREAD_SAFETY_ANALYSIS P2P_THREAD_ANNOTATION(no_thread_safety_analysis)

namespace p2p {

class MutexLock;

// A std::mutex the analysis knows as a capability.
class CAPABILITY("mutex") Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  void Lock() ACQUIRE() { mutex_.lock(); }
  void Unlock() RELEASE() { mutex_.unlock(); }

 private:
  friend class MutexLock;
  std::mutex mutex_;
};

// Holds a Mutex for its scope, and waits on condition variables with it.
class SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex& mutex) ACQUIRE(mutex) : lock_(mutex.mutex_) {}
  ~MutexLock() RELEASE() = default;
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

  // Releases the mutex until `wake` is notified (or wakes spuriously), then holds it again.
  void Wait(std::condition_variable& wake) { wake.wait(lock_); }

  // Wait, but returns at `deadline` at the latest: false when it returned at the deadline.
  template <class Clock, class Duration>
  bool WaitUntil(std::condition_variable& wake,
                 const std::chrono::time_point<Clock, Duration>& deadline) {
    return wake.wait_until(lock_, deadline) == std::cv_status::no_timeout;
  }

 private:
  std::unique_lock<std::mutex> lock_;
};

}  // namespace p2p
