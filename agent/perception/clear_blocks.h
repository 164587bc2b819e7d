#pragma once

// Passing the parts of a packed frame that equal its background. Active pixels are sparse: most
// 128-byte blocks (16 words, 1,024 pixels) of a frame equal the background's, and the component
// labeler's scan passes each with one test. On x86-64 CPUs with AVX2 a block is four 32-byte
// loads a side, chosen at run time (one binary for every x86-64); elsewhere eight 16-byte ones.

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace bootstrap::perception {

// Two words, XORed and ORed 16 bytes at a time (one SSE2 register on x86-64).
using Bytes16 = uint64_t __attribute__((vector_size(16)));

// The 16 bytes at p; kAligned where p is known to be 16-byte aligned (the load then folds into
// the XOR that takes it).
template <bool kAligned = false>
__attribute__((always_inline)) inline Bytes16 Load16(const uint8_t* p) {
  if constexpr (kAligned) p = static_cast<const uint8_t*>(__builtin_assume_aligned(p, 16));
  Bytes16 v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}

// Passes the blocks of 16 words (word k is bytes [8k, 8k + 8)) from word `w` in which `frame`
// XOR `background` (`frame` alone when `background` is null) is zero: returns the first r >= w
// from which it does not know that, with words [w, r) zero and either r + 16 > words or a set
// bit in words [r, r + 16). Reads no byte past word `words`.
size_t SkipClearBlocks(const uint8_t* frame, const uint8_t* background, size_t w, size_t words);

// Whether this CPU and operating system run AVX2 (asked once).
bool CpuHasAvx2();

// The two ways SkipClearBlocks takes, for tests; the AVX2 one only where CpuHasAvx2() (it
// checks).
size_t SkipClearBlocksPortable(const uint8_t* frame, const uint8_t* background, size_t w,
                               size_t words);
#if defined(__x86_64__)
size_t SkipClearBlocksAvx2(const uint8_t* frame, const uint8_t* background, size_t w, size_t words);
#endif

}  // namespace bootstrap::perception
