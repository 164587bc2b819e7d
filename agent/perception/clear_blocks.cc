#include "agent/perception/clear_blocks.h"

#include <cstring>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "pong/common/check.h"

namespace bootstrap::perception {
namespace {

// 16-byte vectors: loads at addresses known to be 16-byte aligned fold into the XOR.
template <bool kSubtract, bool kAligned>
size_t PortableBlocks(const uint8_t* f, const uint8_t* b, size_t w, size_t words) {
  for (; w + 16 <= words; w += 16) {
    Bytes16 v[8];
    for (size_t k = 0; k < 8; ++k) {
      v[k] = Load16<kAligned>(f + 8 * w + 16 * k);
      if constexpr (kSubtract) v[k] ^= Load16<kAligned>(b + 8 * w + 16 * k);
    }
    const Bytes16 any = ((v[0] | v[1]) | (v[2] | v[3])) | ((v[4] | v[5]) | (v[6] | v[7]));
    if ((any[0] | any[1]) != 0) break;
  }
  return w;
}

template <bool kSubtract>
size_t Portable(const uint8_t* f, const uint8_t* b, size_t w, size_t words) {
  const auto misaligned = [&](size_t bytes) {
    return ((reinterpret_cast<uintptr_t>(f + 8 * w) |
             (kSubtract ? reinterpret_cast<uintptr_t>(b + 8 * w) : 0)) &
            bytes) != 0;
  };
  if (w < words && misaligned(8)) {
    // Ahead of an aligned word: the next word alone.
    uint64_t fw;
    std::memcpy(&fw, f + 8 * w, sizeof(fw));
    if constexpr (kSubtract) {
      uint64_t bw;
      std::memcpy(&bw, b + 8 * w, sizeof(bw));
      fw ^= bw;
    }
    if (fw != 0) return w;
    ++w;
  }
  return misaligned(15) ? PortableBlocks<kSubtract, false>(f, b, w, words)
                        : PortableBlocks<kSubtract, true>(f, b, w, words);
}

#if defined(__x86_64__)
__attribute__((target("avx2"), always_inline)) inline __m256i Load32(const uint8_t* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

template <bool kSubtract>
__attribute__((target("avx2"))) size_t Avx2(const uint8_t* f, const uint8_t* b, size_t w,
                                            size_t words) {
  for (; w + 16 <= words; w += 16) {
    const uint8_t* pf = f + 8 * w;
    __m256i v0 = Load32(pf);
    __m256i v1 = Load32(pf + 32);
    __m256i v2 = Load32(pf + 64);
    __m256i v3 = Load32(pf + 96);
    if constexpr (kSubtract) {
      const uint8_t* pb = b + 8 * w;
      v0 = _mm256_xor_si256(v0, Load32(pb));
      v1 = _mm256_xor_si256(v1, Load32(pb + 32));
      v2 = _mm256_xor_si256(v2, Load32(pb + 64));
      v3 = _mm256_xor_si256(v3, Load32(pb + 96));
    }
    const __m256i any = _mm256_or_si256(_mm256_or_si256(v0, v1), _mm256_or_si256(v2, v3));
    if (_mm256_testz_si256(any, any) == 0) break;
  }
  return w;
}
#endif

}  // namespace

size_t SkipClearBlocksPortable(const uint8_t* frame, const uint8_t* background, size_t w,
                               size_t words) {
  return background != nullptr ? Portable<true>(frame, background, w, words)
                               : Portable<false>(frame, nullptr, w, words);
}

bool CpuHasAvx2() {
#if defined(__x86_64__)
  // libgcc's answer counts the operating system's part: it saves the 32-byte registers.
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has;
#else
  return false;
#endif
}

#if defined(__x86_64__)
namespace {

size_t Avx2Blocks(const uint8_t* frame, const uint8_t* background, size_t w, size_t words) {
  return background != nullptr ? Avx2<true>(frame, background, w, words)
                               : Avx2<false>(frame, nullptr, w, words);
}

}  // namespace

size_t SkipClearBlocksAvx2(const uint8_t* frame, const uint8_t* background, size_t w,
                           size_t words) {
  P2P_CHECK_MSG(CpuHasAvx2(), "this CPU or operating system does not run AVX2");
  return Avx2Blocks(frame, background, w, words);
}
#endif

size_t SkipClearBlocks(const uint8_t* frame, const uint8_t* background, size_t w, size_t words) {
#if defined(__x86_64__)
  if (CpuHasAvx2()) return Avx2Blocks(frame, background, w, words);
#endif
  return SkipClearBlocksPortable(frame, background, w, words);
}

}  // namespace bootstrap::perception
