// Compiled by check_thread_safety.sh with the Clang build's warning flags: as is it must
// compile, and with -DP2P_BREAK_LOCKING it must fail with the two thread-safety errors below,
// which proves the analysis runs over common/mutex.h's annotations.
#include "common/mutex.h"

namespace {

class Counter {
 public:
  void Increment() EXCLUDES(mutex_) {
    p2p::MutexLock lock(mutex_);
    AddLocked(1);
  }
#if defined(P2P_BREAK_LOCKING)
  // Writes a GUARDED_BY field without its mutex.
  void IncrementUnlocked() { ++count_; }
  // Calls a REQUIRES function without its mutex.
  void AddUnlocked() { AddLocked(2); }
#endif

 private:
  void AddLocked(int n) REQUIRES(mutex_) { count_ += n; }

  p2p::Mutex mutex_;
  int count_ GUARDED_BY(mutex_) = 0;
};

}  // namespace

int main() {
  Counter counter;
  counter.Increment();
  return 0;
}
