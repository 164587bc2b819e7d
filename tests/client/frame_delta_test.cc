// FRAME_ENCODING_ROW_DELTA on the client without a server: ApplyRowDelta against a reference
// encoder written here (the rows that differ, each as ROW_RUNS writes a row), every malformed
// delta refused with a message naming what is wrong and the base left as it was, and the
// client's per-world frame cache (client/src/frame_cache.h: key frames, deltas, lost bases).

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "client/src/frame_cache.h"
#include "pong/client/frame_decoding.h"
#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "pong/v1/pong.pb.h"

namespace {

using pong::v1::Frame;

// A frame as rows of pixels.
using Pixels = std::vector<std::vector<bool>>;

void PutVarint(uint64_t value, std::string& out) {
  while (value >= 0x80) {
    out.push_back(static_cast<char>((value & 0x7f) | 0x80));
    value >>= 7;
  }
  out.push_back(static_cast<char>(value));
}

// One row as ROW_RUNS writes it: its run count, then (skip, length) of each maximal run.
void PutRow(const std::vector<bool>& row, std::string& out) {
  std::vector<std::pair<uint64_t, uint64_t>> runs;
  size_t end = 0;  // where the previous run ended
  for (size_t x = 0; x < row.size();) {
    if (!row[x]) {
      ++x;
      continue;
    }
    size_t stop = x;
    while (stop < row.size() && row[stop]) ++stop;
    runs.emplace_back(x - end, stop - x);
    end = stop;
    x = stop;
  }
  PutVarint(runs.size(), out);
  for (const auto& [skip, length] : runs) {
    PutVarint(skip, out);
    PutVarint(length, out);
  }
}

// The ROW_DELTA data of `to` against `from`: each row that differs, in order, after its skip.
std::string RowDelta(const Pixels& from, const Pixels& to) {
  std::string out;
  int64_t previous = -1;
  for (size_t y = 0; y < to.size(); ++y) {
    if (from[y] == to[y]) continue;
    PutVarint(static_cast<uint64_t>(static_cast<int64_t>(y) - previous - 1), out);
    PutRow(to[y], out);
    previous = static_cast<int64_t>(y);
  }
  return out;
}

std::string RowRuns(const Pixels& pixels) {
  std::string out;
  for (const auto& row : pixels) PutRow(row, out);
  return out;
}

std::string Packed(const Pixels& pixels) {
  const int h = static_cast<int>(pixels.size());
  const int w = static_cast<int>(pixels.front().size());
  p2p::BitFrame frame(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) frame.Set(x, y, pixels[y][x]);
  }
  return {reinterpret_cast<const char*>(frame.bytes().data()), frame.bytes().size()};
}

// Pong-like: a few boxes on a dark field.
Pixels Boxes(p2p::Rng& rng, int w, int h) {
  Pixels pixels(h, std::vector<bool>(w, false));
  for (int box = 0; box < 4; ++box) {
    const int x0 = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(w)));
    const int y0 = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(h)));
    const int bw = 1 + static_cast<int>(rng.UniformInt(static_cast<uint64_t>(w) / 3 + 1));
    const int bh = 1 + static_cast<int>(rng.UniformInt(static_cast<uint64_t>(h) / 3 + 1));
    for (int y = y0; y < std::min(h, y0 + bh); ++y) {
      for (int x = x0; x < std::min(w, x0 + bw); ++x) pixels[y][x] = true;
    }
  }
  return pixels;
}

Frame DeltaFrame(std::string data, uint32_t w, uint32_t h, uint64_t number = 2) {
  Frame frame;
  frame.set_width(w);
  frame.set_height(h);
  frame.set_encoding(pong::v1::FRAME_ENCODING_ROW_DELTA);
  frame.set_number(number);
  frame.set_data(std::move(data));
  return frame;
}

p2p::Status Apply(const Frame& frame, std::string& base) {
  return pong::client::ApplyRowDelta(
      frame, std::span(reinterpret_cast<uint8_t*>(base.data()), base.size()));
}

TEST(ApplyRowDelta, TurnsTheBaseIntoTheFrameTheReferenceEncoderEncoded) {
  p2p::Rng rng(7);
  // 300: odd rows start in the middle of a byte; 13 and 1: every row does but the first.
  for (const auto& [w, h] : std::vector<std::pair<int, int>>{{300, 200}, {13, 7}, {1, 5}, {8, 3}}) {
    Pixels from = Boxes(rng, w, h);
    for (int step = 0; step < 20; ++step) {
      const Pixels to = step % 5 == 4 ? from : Boxes(rng, w, h);  // now and then no change
      std::string base = Packed(from);
      const Frame delta = DeltaFrame(RowDelta(from, to), w, h);
      ASSERT_TRUE(Apply(delta, base).ok()) << w << " x " << h << " step " << step;
      EXPECT_EQ(base, Packed(to)) << w << " x " << h << " step " << step;
      from = to;
    }
  }
}

TEST(ApplyRowDelta, ClearsOnlyTheListedRowsBitsWhereRowsShareAByte) {
  // 12 x 3, all on: row 1 is bits 12..23, sharing byte 1 with row 0.
  const Pixels on(3, std::vector<bool>(12, true));
  Pixels cleared = on;
  cleared[1].assign(12, false);
  std::string base = Packed(on);
  std::string data;
  PutVarint(1, data);  // row 0 + 1
  PutVarint(0, data);  // no runs: the row goes dark
  ASSERT_TRUE(Apply(DeltaFrame(data, 12, 3), base).ok());
  EXPECT_EQ(base, Packed(cleared));
  // And lit again, one pixel at its last column, next to row 2's first.
  Pixels one = cleared;
  one[1][11] = true;
  ASSERT_TRUE(Apply(DeltaFrame(RowDelta(cleared, one), 12, 3), base).ok());
  EXPECT_EQ(base, Packed(one));
}

TEST(ApplyRowDelta, EmptyDataKeepsTheBase) {
  p2p::Rng rng(3);
  const Pixels pixels = Boxes(rng, 300, 200);
  std::string base = Packed(pixels);
  ASSERT_TRUE(Apply(DeltaFrame("", 300, 200), base).ok());
  EXPECT_EQ(base, Packed(pixels));
}

// Data of varints: {row skip, run count, skip, length, ...}.
std::string Varints(std::initializer_list<uint64_t> values) {
  std::string out;
  for (const uint64_t v : values) PutVarint(v, out);
  return out;
}

TEST(ApplyRowDelta, RefusesEveryMalformedDeltaNamingTheFaultAndKeepsTheBase) {
  struct Case {
    std::string data;
    std::string message;
  };
  const std::vector<Case> cases = {
      {Varints({0, 1, 0, 0}), "at byte 4, row 0: run 0 has length 0"},
      {Varints({2, 1, 5, 4}), "row 2: run 0 (skip 5, length 4) ends past the width 8"},
      {Varints({0, 2, 0, 4, 0, 5}), "run 1 (skip 0, length 5) ends past the width 8"},
      {Varints({0, 9}), "9 runs do not fit a row of width 8"},
      {Varints({4}), "row skip 4 lists row 4, past the height 4"},
      {Varints({1, 0, 2, 0}), "row skip 2 lists row 4, past the height 4"},
      {Varints({0}), "the data ends inside the row's run count (truncated)"},
      {Varints({0, 1, 2}), "the data ends inside a run's length (truncated)"},
      {Varints({1, 0}) + "\x80", "row 1: the data ends inside a row's skip (truncated)"},
      {std::string("\x80\x80\x80\x80\x80\x01", 6), "a row's skip is a varint longer than 5 bytes"},
      {Varints({0}) + std::string("\xff\xff\xff\xff\xff\x01", 6),
       "the row's run count is a varint longer than 5 bytes"},
  };
  const Pixels pixels = {{true, false, true, true, false, false, true, true},
                         {false, true, false, false, true, true, false, false},
                         {true, true, true, true, true, true, true, true},
                         {false, false, false, false, false, false, false, true}};
  for (const Case& c : cases) {
    std::string base = Packed(pixels);
    const p2p::Status s = Apply(DeltaFrame(c.data, 8, 4), base);
    EXPECT_EQ(s.code(), p2p::StatusCode::kInvalidArgument) << c.message;
    EXPECT_NE(s.message().find("FRAME_ENCODING_ROW_DELTA frame (8 x 4"), std::string::npos)
        << s.message();
    EXPECT_NE(s.message().find(c.message), std::string::npos) << s.message();
    EXPECT_EQ(base, Packed(pixels)) << "the base changed on: " << c.message;
  }
}

TEST(ApplyRowDelta, RefusesAnotherEncodingABadSizeAndABaseOfAnotherSize) {
  std::string base(4, '\0');  // 8 x 4
  Frame frame = DeltaFrame("", 8, 4);
  frame.set_encoding(pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_NE(Apply(frame, base).message().find("is FRAME_ENCODING_ROW_RUNS, not"),
            std::string::npos);
  EXPECT_NE(Apply(DeltaFrame("", 0, 4), base).message().find("bad size 0 x 4"), std::string::npos);
  EXPECT_NE(Apply(DeltaFrame("", 8, 5), base).message().find("its base frame is 4 bytes"),
            std::string::npos);
}

TEST(DecodeFrame, RefusesADeltaWhichNeedsItsBase) {
  p2p::BitFrame out;
  const p2p::Status s = pong::client::DecodeFrame(DeltaFrame("", 8, 4, 9), out);
  EXPECT_EQ(s.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("frame 9 is FRAME_ENCODING_ROW_DELTA"), std::string::npos)
      << s.message();
  EXPECT_NE(s.message().find("since frame 8"), std::string::npos) << s.message();
}

// The frame cache, as a Client uses it.

pong::v1::Observation Wire(uint64_t world, const Frame& frame, uint32_t step) {
  pong::v1::Observation o;
  o.set_world_id(world);
  o.set_step(step);
  *o.mutable_frame() = frame;
  return o;
}

Frame KeyFrame(const Pixels& pixels, uint64_t number) {
  Frame frame = DeltaFrame(RowRuns(pixels), static_cast<uint32_t>(pixels.front().size()),
                           static_cast<uint32_t>(pixels.size()), number);
  frame.set_encoding(pong::v1::FRAME_ENCODING_ROW_RUNS);
  return frame;
}

std::string Bytes(const pong::client::Observation& o) {
  return {reinterpret_cast<const char*>(o.frame().bytes().data()), o.frame().bytes().size()};
}

TEST(FrameCache, DrawsEachDeltaOntoTheWorldsLastFrameAndHandsOutACopy) {
  p2p::Rng rng(11);
  pong::client::FrameCache cache;
  cache.Track(5);
  EXPECT_TRUE(cache.WantsFullFrame(5));
  EXPECT_FALSE(cache.WantsFullFrame(6));  // not a ROW_DELTA world
  Pixels pixels = Boxes(rng, 300, 200);
  pong::client::Observation out;
  auto key = Wire(5, KeyFrame(pixels, 1), 0);
  ASSERT_TRUE(cache.Take(key, out).ok());
  EXPECT_FALSE(cache.WantsFullFrame(5));
  EXPECT_EQ(Bytes(out), Packed(pixels));
  const std::string first = Bytes(out);
  for (uint64_t number = 2; number < 10; ++number) {
    const Pixels next = Boxes(rng, 300, 200);
    auto wire = Wire(5, DeltaFrame(RowDelta(pixels, next), 300, 200, number), 7);
    pong::client::Observation fresh;  // a new observation each time: the frame is a copy
    ASSERT_TRUE(cache.Take(wire, fresh).ok());
    EXPECT_EQ(Bytes(fresh), Packed(next));
    EXPECT_EQ(fresh.step, 7u);
    EXPECT_EQ(fresh.world_id, 5u);
    pixels = next;
  }
  EXPECT_EQ(Bytes(out), first);  // `out` kept its own frame
}

TEST(FrameCache, ADeltaAgainstAnotherBaseIsAnErrorAndTheNextStepAsksAFullFrame) {
  p2p::Rng rng(5);
  pong::client::FrameCache cache;
  const Pixels pixels = Boxes(rng, 40, 20);
  pong::client::Observation out;
  auto key = Wire(3, KeyFrame(pixels, 4), 0);
  ASSERT_TRUE(cache.Take(key, out).ok());
  const std::string held = Bytes(out);
  auto skipped = Wire(3, DeltaFrame(RowDelta(pixels, Boxes(rng, 40, 20)), 40, 20, 6), 2);
  const p2p::Status s = cache.Take(skipped, out);
  EXPECT_EQ(s.code(), p2p::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("world 3: frame 6 is FRAME_ENCODING_ROW_DELTA against frame 5, but "
                             "this client holds frame 4; the next Step asks a full frame"),
            std::string::npos)
      << s.message();
  EXPECT_EQ(Bytes(out), held);  // the observation is unchanged
  EXPECT_TRUE(cache.WantsFullFrame(3));
  // Nothing held now: even the delta that would have followed is refused.
  auto next = Wire(3, DeltaFrame("", 40, 20, 5), 2);
  EXPECT_NE(cache.Take(next, out).message().find("holds no frame of the world"), std::string::npos);
  // A key frame recovers.
  auto full = Wire(3, KeyFrame(pixels, 7), 3);
  ASSERT_TRUE(cache.Take(full, out).ok());
  EXPECT_FALSE(cache.WantsFullFrame(3));
  EXPECT_EQ(Bytes(out), Packed(pixels));
}

TEST(FrameCache, AMalformedDeltaForgetsTheBaseAndNamesTheWorld) {
  p2p::Rng rng(9);
  pong::client::FrameCache cache;
  const Pixels pixels = Boxes(rng, 8, 4);
  pong::client::Observation out;
  auto key = Wire(2, KeyFrame(pixels, 1), 0);
  ASSERT_TRUE(cache.Take(key, out).ok());
  auto bad = Wire(2, DeltaFrame(Varints({0, 1, 0, 0}), 8, 4, 2), 1);
  const p2p::Status s = cache.Take(bad, out);
  EXPECT_EQ(s.code(), p2p::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("world 2: FRAME_ENCODING_ROW_DELTA frame"), std::string::npos);
  EXPECT_NE(s.message().find("the next Step asks a full frame"), std::string::npos);
  EXPECT_TRUE(cache.WantsFullFrame(2));
}

TEST(FrameCache, ForgetsOnRequestAndDropsAClosedWorld) {
  p2p::Rng rng(1);
  pong::client::FrameCache cache;
  pong::client::Observation out;
  for (const uint64_t world : {1u, 2u}) {
    auto key = Wire(world, KeyFrame(Boxes(rng, 8, 4), 1), 0);
    ASSERT_TRUE(cache.Take(key, out).ok());
  }
  cache.Forget(1);
  EXPECT_TRUE(cache.WantsFullFrame(1));
  EXPECT_FALSE(cache.WantsFullFrame(2));
  cache.ForgetAll();
  EXPECT_TRUE(cache.WantsFullFrame(2));
  cache.Drop(2);
  EXPECT_FALSE(cache.WantsFullFrame(2));  // no longer known
}

TEST(FrameCache, TakesAnUnnumberedFrameAsObservationTakeDoes) {
  pong::client::FrameCache cache;
  pong::client::Observation out;
  Frame packed;
  packed.set_width(8);
  packed.set_height(1);
  packed.set_encoding(pong::v1::FRAME_ENCODING_PACKED_BITS);
  packed.set_data(std::string(1, '\x81'));
  auto wire = Wire(4, packed, 0);
  ASSERT_TRUE(cache.Take(wire, out).ok());
  EXPECT_EQ(Bytes(out), std::string(1, '\x81'));
  EXPECT_FALSE(cache.WantsFullFrame(4));
}

}  // namespace
