#pragma once

// Counts the heap allocations (malloc, calloc and realloc, which operator new and Eigen's
// allocator use) made while an AllocationCounter is alive, for tests that check per-step paths
// allocate nothing. Linking allocation_counter.cc interposes those functions in the test
// binary (glibc), or hooks the sanitizer's allocator under ASan. One counter at a time.

#include <cstdint>

namespace bootstrap::testing {

class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  // Allocations since construction.
  int64_t count() const;
};

}  // namespace bootstrap::testing
