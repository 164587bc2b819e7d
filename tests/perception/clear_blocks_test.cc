#include "agent/perception/clear_blocks.h"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "pong/common/rng.h"

namespace bootstrap::perception {
namespace {

using SkipFunction = std::function<size_t(const uint8_t*, const uint8_t*, size_t, size_t)>;

// Checks `skip`'s contract from every start word of frames of 0 to 80 words at each of the 16
// byte offsets of an allocation that ends where the frame does (a read past it is a heap
// overflow under ASan), each frame alone and against a random background, with none, one or a
// few pixels unlike the background.
void CheckContract(const SkipFunction& skip) {
  p2p::Rng rng(7);
  for (size_t words = 0; words <= 80; ++words) {
    for (size_t offset = 0; offset < 16; ++offset) {
      for (const int differing : {0, 1, 3}) {
        for (const bool subtract : {false, true}) {
          std::vector<uint8_t> background(offset + 8 * words);
          for (size_t i = offset; i < background.size() && subtract; ++i) {
            background[i] = static_cast<uint8_t>(rng.Next());
          }
          std::vector<uint8_t> frame = background;
          for (int k = 0; k < differing && words > 0; ++k) {
            const size_t bit = rng.UniformInt(64 * words);
            frame[offset + bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
          }
          std::vector<bool> differs(words);
          for (size_t k = 0; k < words; ++k) {
            differs[k] = std::memcmp(&frame[offset + 8 * k], &background[offset + 8 * k], 8) != 0;
          }
          const uint8_t* f = frame.data() + offset;
          const uint8_t* b = subtract ? background.data() + offset : nullptr;
          for (size_t w = 0; w <= words; ++w) {
            const std::string where = "words " + std::to_string(words) + ", offset " +
                                      std::to_string(offset) + ", from " + std::to_string(w) +
                                      (subtract ? ", against a background" : ", alone");
            const size_t r = skip(f, b, w, words);
            ASSERT_GE(r, w) << where;
            ASSERT_LE(r, words) << where;
            for (size_t k = w; k < r; ++k) ASSERT_FALSE(differs[k]) << where << ": passed " << k;
            if (r + 16 <= words) {
              bool any = false;
              for (size_t k = r; k < r + 16; ++k) any = any || differs[k];
              ASSERT_TRUE(any) << where << ": stopped at " << r << ", a block that is clear";
            }
          }
        }
      }
    }
  }
}

// `bytes` bytes that end where a readable page does, the page after it unreadable: a read past
// them is a segmentation fault in any build.
class GuardedBytes {
 public:
  explicit GuardedBytes(size_t bytes) {
    const auto page = static_cast<size_t>(sysconf(_SC_PAGESIZE));
    span_ = (bytes + page - 1) / page * page + page;
    void* base = mmap(nullptr, span_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    EXPECT_NE(base, MAP_FAILED);
    base_ = static_cast<uint8_t*>(base);
    EXPECT_EQ(mprotect(base_ + span_ - page, page, PROT_NONE), 0);
    data_ = base_ + span_ - page - bytes;
  }
  GuardedBytes(const GuardedBytes&) = delete;
  GuardedBytes& operator=(const GuardedBytes&) = delete;
  ~GuardedBytes() { munmap(base_, span_); }
  uint8_t* data() const { return data_; }

 private:
  size_t span_ = 0;
  uint8_t* base_ = nullptr;
  uint8_t* data_ = nullptr;
};

// From every start word of a frame and a background of 0 to 80 words that end at an unreadable
// page, both all zero (every block passed up to the end) and with the last pixel set.
void CheckReadsNoBytePastTheFrame(const SkipFunction& skip) {
  for (size_t words = 0; words <= 80; ++words) {
    GuardedBytes frame(8 * words);
    GuardedBytes background(8 * words);
    for (const bool last_set : {false, true}) {
      if (last_set && words > 0) frame.data()[8 * words - 1] = 1;
      for (size_t w = 0; w <= words; ++w) {
        EXPECT_LE(skip(frame.data(), background.data(), w, words), words);
        EXPECT_LE(skip(frame.data(), nullptr, w, words), words);
      }
    }
  }
}

TEST(SkipClearBlocks, StopsAtABlockThatDiffers) { CheckContract(SkipClearBlocks); }

TEST(SkipClearBlocks, ReadsNoBytePastTheFrame) {
  CheckReadsNoBytePastTheFrame(SkipClearBlocksPortable);
#if defined(__x86_64__)
  if (CpuHasAvx2()) CheckReadsNoBytePastTheFrame(SkipClearBlocksAvx2);
#endif
}

TEST(SkipClearBlocks, The16ByteWayKeepsTheContract) { CheckContract(SkipClearBlocksPortable); }

#if defined(__x86_64__)
TEST(SkipClearBlocks, TheAvx2WayKeepsTheContract) {
  if (!CpuHasAvx2()) GTEST_SKIP() << "this CPU or operating system does not run AVX2";
  CheckContract(SkipClearBlocksAvx2);
}
#endif

}  // namespace
}  // namespace bootstrap::perception
