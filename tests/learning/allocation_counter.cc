#include "tests/learning/allocation_counter.h"

#include <atomic>
#include <cstddef>

// Under AddressSanitizer, whose allocator serves every malloc, calloc, realloc and operator new,
// the counter installs the sanitizer's malloc hook, which sees each of them. Otherwise it
// interposes glibc's malloc, calloc and realloc (which exports the real ones as __libc_*):
// operator new (libstdc++) and Eigen's aligned allocator call malloc, so these three see every
// allocation of a step, whoever makes it.

#if defined(__SANITIZE_ADDRESS__)
#define P2P_ALLOCATION_HOOKS 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define P2P_ALLOCATION_HOOKS 1
#endif
#endif

#ifdef P2P_ALLOCATION_HOOKS
#include <sanitizer/allocator_interface.h>
#endif

namespace {
std::atomic<bool> g_counting{false};
std::atomic<int64_t> g_allocations{0};

void Count() {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
}
}  // namespace

#ifdef P2P_ALLOCATION_HOOKS

namespace {
void OnMalloc(const volatile void*, std::size_t) { Count(); }
void OnFree(const volatile void*) {}
// Installs the hooks before main, once.
[[maybe_unused]] const bool g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(OnMalloc, OnFree) != 0;
}  // namespace

#else

// glibc exports its allocator under these reserved names; interposing malloc needs them.
// NOLINTBEGIN(bugprone-reserved-identifier)
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t nmemb, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
}
// NOLINTEND(bugprone-reserved-identifier)

extern "C" {
void* malloc(std::size_t size) noexcept {
  Count();
  return __libc_malloc(size);
}
void* calloc(std::size_t nmemb, std::size_t size) noexcept {
  Count();
  return __libc_calloc(nmemb, size);
}
void* realloc(void* ptr, std::size_t size) noexcept {
  Count();
  return __libc_realloc(ptr, size);
}
}

#endif

namespace bootstrap::testing {

AllocationCounter::AllocationCounter() {
  g_allocations = 0;
  g_counting = true;
}
AllocationCounter::~AllocationCounter() { g_counting = false; }
int64_t AllocationCounter::count() const { return g_allocations.load(); }

}  // namespace bootstrap::testing
