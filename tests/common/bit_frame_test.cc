// BitFrame and BitFrameView: the packed layout shared with the wire (pixel i at bit 7 - i % 8
// of byte i / 8, the last byte zero-padded), pixel access, spans and their clipping, and the
// bit-range fill the frame decoders use.
#include "pong/common/bit_frame.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <span>
#include <vector>

#include "pong/common/rng.h"

namespace p2p {
namespace {

TEST(PackedSize, RoundsUpToWholeBytes) {
  EXPECT_EQ(PackedSize(0, 0), 0u);
  EXPECT_EQ(PackedSize(1, 1), 1u);
  EXPECT_EQ(PackedSize(8, 1), 1u);
  EXPECT_EQ(PackedSize(3, 3), 2u);  // 9 bits
  EXPECT_EQ(PackedSize(300, 200), 7500u);
  EXPECT_EQ(PackedSize(65536, 65536), 536870912u);  // no int overflow
}

TEST(BitFrame, NewFrameIsAllOff) {
  const BitFrame frame(300, 200);
  EXPECT_EQ(frame.width(), 300);
  EXPECT_EQ(frame.height(), 200);
  EXPECT_EQ(frame.pixel_count(), 60000u);
  EXPECT_EQ(frame.bytes().size(), 7500u);
  EXPECT_EQ(frame.CountOn(), 0u);
}

TEST(BitFrame, PixelsPackRowMajorMostSignificantBitFirst) {
  BitFrame frame(10, 2);  // 20 pixels, 3 bytes
  frame.Set(0, 0, true);  // pixel 0: byte 0, bit 7
  EXPECT_EQ(frame.bytes()[0], 0x80);
  frame.Set(7, 0, true);  // pixel 7: byte 0, bit 0
  EXPECT_EQ(frame.bytes()[0], 0x81);
  frame.Set(8, 0, true);  // pixel 8: byte 1, bit 7
  EXPECT_EQ(frame.bytes()[1], 0x80);
  frame.Set(0, 1, true);  // pixel 10: byte 1, bit 5
  EXPECT_EQ(frame.bytes()[1], 0xa0);
  frame.Set(9, 1, true);  // pixel 19, the last: byte 2, bit 4; bits 3..0 are padding
  EXPECT_EQ(frame.bytes()[2], 0x10);
  EXPECT_EQ(frame.CountOn(), 5u);
}

TEST(BitFrame, SetGetAndFlipRoundTrip) {
  BitFrame frame(37, 23);  // rows that do not align with bytes
  Rng rng(1);
  std::vector<bool> truth(frame.pixel_count());
  for (int y = 0; y < frame.height(); ++y) {
    for (int x = 0; x < frame.width(); ++x) {
      const bool on = rng.Bernoulli(0.4);
      frame.Set(x, y, on);
      truth[static_cast<size_t>(y) * 37 + x] = on;
    }
  }
  frame.Flip(0);
  truth[0] = !truth[0];
  frame.Flip(frame.pixel_count() - 1);
  truth.back() = !truth.back();
  size_t on = 0;
  for (int y = 0; y < frame.height(); ++y) {
    for (int x = 0; x < frame.width(); ++x) {
      ASSERT_EQ(frame.Get(x, y), truth[static_cast<size_t>(y) * 37 + x]) << x << "," << y;
      on += truth[static_cast<size_t>(y) * 37 + x] ? 1 : 0;
    }
  }
  EXPECT_EQ(frame.CountOn(), on);
  // 851 pixels in 107 bytes: the 5 padding bits of the last byte stay zero.
  EXPECT_EQ(frame.bytes().back() & 0x1f, 0);
  frame.Set(3, 3, true);
  frame.Set(3, 3, false);
  EXPECT_FALSE(frame.Get(3, 3));
}

TEST(BitFrame, SetRowSpanIsInclusiveAndClipped) {
  BitFrame frame(10, 3);
  frame.SetRowSpan(1, 2, 4);
  EXPECT_EQ(frame.CountOn(), 3u);
  EXPECT_FALSE(frame.Get(1, 1));
  EXPECT_TRUE(frame.Get(2, 1));
  EXPECT_TRUE(frame.Get(4, 1));
  EXPECT_FALSE(frame.Get(5, 1));

  frame.Clear();
  frame.SetRowSpan(0, -5, 100);  // clipped to the row
  EXPECT_EQ(frame.CountOn(), 10u);
  frame.SetRowSpan(-1, 0, 9);  // rows outside the frame are ignored
  frame.SetRowSpan(3, 0, 9);
  frame.SetRowSpan(2, 6, 5);  // an empty span
  EXPECT_EQ(frame.CountOn(), 10u);
}

TEST(BitFrame, ClearTurnsEveryPixelOff) {
  BitFrame frame(300, 200);
  for (int y = 0; y < 200; ++y) frame.SetRowSpan(y, 0, 299);
  EXPECT_EQ(frame.CountOn(), 60000u);
  frame.Clear();
  EXPECT_EQ(frame.CountOn(), 0u);
  EXPECT_EQ(frame, BitFrame(300, 200));
}

TEST(BitFrame, AssignCopiesAndReusesTheAllocationOfTheSameSize) {
  BitFrame source(300, 200);
  source.Set(150, 100, true);
  BitFrame target(300, 200);
  const uint8_t* storage = target.bytes().data();
  target.Assign(source.view());
  EXPECT_EQ(target, source);
  EXPECT_EQ(target.bytes().data(), storage);

  BitFrame small(4, 2);
  small.Assign(source);
  EXPECT_EQ(small.width(), 300);
  EXPECT_EQ(small.height(), 200);
  EXPECT_TRUE(small.Get(150, 100));
}

TEST(BitFrame, AssignFromPackedBytes) {
  const std::vector<uint8_t> packed = {0xff, 0x80};  // 3 x 3: the first 9 pixels on
  BitFrame frame;
  frame.Assign(3, 3, packed);
  EXPECT_EQ(frame.CountOn(), 9u);
  EXPECT_TRUE(frame.Get(2, 2));
}

TEST(BitFrame, EqualityComparesSizeAndPixels) {
  BitFrame a(10, 10);
  BitFrame b(10, 10);
  EXPECT_EQ(a, b);
  b.Set(9, 9, true);
  EXPECT_NE(a, b);
  EXPECT_NE(BitFrame(10, 20), BitFrame(20, 10));  // same byte count, other shape
}

TEST(BitFrameView, ReadsTheFrameWhereItLies) {
  BitFrame frame(9, 2);
  frame.Set(8, 1, true);
  const BitFrameView view = frame;
  EXPECT_EQ(view.width(), 9);
  EXPECT_EQ(view.height(), 2);
  EXPECT_EQ(view.pixel_count(), 18u);
  EXPECT_EQ(view.bytes().data(), frame.bytes().data());
  EXPECT_TRUE(view.Get(8, 1));
  EXPECT_FALSE(view.Get(7, 1));
  frame.Set(0, 0, true);  // a view sees later writes
  EXPECT_TRUE(view.Get(0, 0));
}

TEST(BitFrameView, OverRawBytes) {
  const std::vector<uint8_t> packed = {0x40};  // 2 x 2: pixel 1 on
  const BitFrameView view(2, 2, packed);
  EXPECT_FALSE(view.Get(0, 0));
  EXPECT_TRUE(view.Get(1, 0));
  EXPECT_FALSE(view.Get(0, 1));
  EXPECT_EQ(BitFrameView().pixel_count(), 0u);
}

// Every range [begin, end) over three bytes, beside setting its bits one at a time.
TEST(SetPackedBits, SetsExactlyTheRangeForEveryBeginAndEnd) {
  for (uint64_t begin = 0; begin < 24; ++begin) {
    for (uint64_t end = begin + 1; end <= 24; ++end) {
      std::vector<uint8_t> packed(3, 0);
      SetPackedBits(packed.data(), begin, end);
      BitFrame expected(24, 1);
      for (uint64_t i = begin; i < end; ++i) expected.Set(static_cast<int>(i), 0, true);
      ASSERT_EQ(packed, std::vector<uint8_t>(expected.bytes().begin(), expected.bytes().end()))
          << "[" << begin << ", " << end << ")";
    }
  }
}

TEST(SetPackedBits, KeepsTheBitsAlreadySet) {
  std::vector<uint8_t> packed = {0x01, 0x00};
  SetPackedBits(packed.data(), 12, 14);
  EXPECT_EQ(packed, (std::vector<uint8_t>{0x01, 0x0c}));
}

// Every range [begin, end) over three bytes of set bits, beside clearing its bits one at a time.
TEST(ClearPackedBits, ClearsExactlyTheRangeForEveryBeginAndEnd) {
  for (uint64_t begin = 0; begin < 24; ++begin) {
    for (uint64_t end = begin + 1; end <= 24; ++end) {
      std::vector<uint8_t> packed(3, 0xff);
      ClearPackedBits(packed.data(), begin, end);
      BitFrame expected(24, 1);
      for (uint64_t i = 0; i < 24; ++i) expected.Set(static_cast<int>(i), 0, i < begin || i >= end);
      ASSERT_EQ(packed, std::vector<uint8_t>(expected.bytes().begin(), expected.bytes().end()))
          << "[" << begin << ", " << end << ")";
    }
  }
}

TEST(BitFrameDeathTest, OutOfRangePixelsAreBugs) {
  BitFrame frame(4, 4);
  EXPECT_DEATH((void)frame.Get(4, 0), "CHECK failed");
  EXPECT_DEATH(frame.Set(0, -1, true), "CHECK failed");
  EXPECT_DEATH((void)frame.view().Get(0, 4), "CHECK failed");
}

TEST(BitFrameDeathTest, SizesThatDoNotMatchAreBugs) {
  const std::vector<uint8_t> two_bytes(2, 0);
  EXPECT_DEATH(BitFrameView(4, 5, two_bytes), "CHECK failed");  // 20 pixels: 3 bytes
  BitFrame frame;
  EXPECT_DEATH(frame.Assign(4, 5, two_bytes), "CHECK failed");
  EXPECT_DEATH(BitFrame(0, 3), "CHECK failed: width > 0 && height > 0");
}

}  // namespace
}  // namespace p2p
