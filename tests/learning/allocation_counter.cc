#include "tests/learning/allocation_counter.h"

#include <atomic>
#include <cstddef>

// Every heap allocation of the test binary goes through malloc, calloc or realloc: operator
// new (libstdc++) and Eigen's aligned allocator call malloc. Counting these three, interposed
// over glibc's (which exports the real ones as __libc_*), sees every allocation of a step,
// whoever makes it.

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<int64_t> g_allocations{0};

void Count() {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) noexcept {
  Count();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  Count();
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  Count();
  return __libc_realloc(p, size);
}
}

namespace bootstrap::testing {

AllocationCounter::AllocationCounter() {
  g_allocations = 0;
  g_counting = true;
}
AllocationCounter::~AllocationCounter() { g_counting = false; }
int64_t AllocationCounter::count() const { return g_allocations.load(); }

}  // namespace bootstrap::testing
