// The ROW_RUNS frame encoding end to end in one process: the server's encoder against the C++
// client's decoder on frames with runs across rows and words, long rows and noise, the
// encoder's bytes on a hand-worked frame, the size bound, and the decoder's refusals; a world's
// encoder of what changed (RowRunEncoder) against the stateless encoder over successive frames;
// its ROW_DELTA data applied to the base by a per-pixel reference decoder written here, on random
// frames and frames of play, a hand-worked delta and the delta's size bound.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "pong/client/frame_decoding.h"
#include "pong/common/bit_frame.h"
#include "pong/common/rng.h"
#include "server/codec.h"
#include "server/world/world.h"
#include "tests/server/row_delta_reference.h"

namespace {

pong::v1::Frame Encode(const p2p::BitFrame& frame, pong::v1::FrameEncoding encoding) {
  pong::v1::Frame wire;
  pong::server::EncodeFrame(frame, encoding, wire);
  return wire;
}

p2p::BitFrame RoundTrip(const p2p::BitFrame& frame) {
  const auto wire = Encode(frame, pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_LE(wire.data().size(),
            pong::server::MaxEncodedFrameBytes(frame.width(), frame.height(),
                                               pong::v1::FRAME_ENCODING_ROW_RUNS));
  p2p::BitFrame out;
  const auto status = pong::client::DecodeFrame(wire, out);
  EXPECT_TRUE(status.ok()) << status.message();
  return out;
}

pong::v1::Frame RowRuns(uint32_t width, uint32_t height, std::string data) {
  pong::v1::Frame wire;
  wire.set_width(width);
  wire.set_height(height);
  wire.set_encoding(pong::v1::FRAME_ENCODING_ROW_RUNS);
  wire.set_data(std::move(data));
  return wire;
}

TEST(RowRuns, AHandWorkedFrame) {
  // 10 x 3: row 0 on at x = 1, 2 and 6; row 1 empty; row 2 all on.
  p2p::BitFrame frame(10, 3);
  frame.SetRowSpan(0, 1, 2);
  frame.Set(6, 0, true);
  frame.SetRowSpan(2, 0, 9);
  const auto wire = Encode(frame, pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_EQ(wire.encoding(), pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_EQ(wire.data(), std::string("\x02\x01\x02\x03\x01\x00\x01\x00\x0a", 9));
  EXPECT_EQ(RoundTrip(frame), frame);
}

TEST(RowRuns, RunsAcrossRowsWordsAndTheLastPixel) {
  for (int width : {1, 7, 8, 63, 64, 65, 300}) {
    p2p::BitFrame frame(width, 5);
    // One run from the middle of row 1 to the middle of row 3, and the very last pixel.
    for (int y = 1; y <= 3; ++y) {
      const int from = y == 1 ? width / 2 : 0;
      const int to = y == 3 ? width / 2 : width - 1;
      frame.SetRowSpan(y, from, to);
    }
    frame.Set(width - 1, 4, true);
    EXPECT_EQ(RoundTrip(frame), frame) << "width " << width;
  }
  p2p::BitFrame full(64, 2);
  for (int y = 0; y < 2; ++y) full.SetRowSpan(y, 0, 63);
  EXPECT_EQ(RoundTrip(full), full);
}

TEST(RowRuns, ManyRunsInARowAndRandomFrames) {
  p2p::BitFrame comb(1000, 2);  // 500 runs in row 0: the run count takes two bytes
  for (int x = 0; x < 1000; x += 2) comb.Set(x, 0, true);
  EXPECT_EQ(RoundTrip(comb), comb);
  p2p::Rng rng(5);
  for (double density : {0.001, 0.01, 0.5, 0.99}) {
    p2p::BitFrame frame(300, 200);
    for (size_t i = 0; i < frame.pixel_count(); ++i) {
      if (rng.Uniform01() < density) frame.Flip(i);
    }
    EXPECT_EQ(RoundTrip(frame), frame) << "density " << density;
  }
}

TEST(RowRuns, AnEmptyFrameIsOneZeroPerRow) {
  const p2p::BitFrame frame(300, 200);
  const auto wire = Encode(frame, pong::v1::FRAME_ENCODING_ROW_RUNS);
  EXPECT_EQ(wire.data(), std::string(200, '\0'));
}

// Decoding `data` as a 10 x 2 frame fails, leaves `out` as it was and names `what`.
void ExpectRefused(const std::string& data, const std::string& what) {
  p2p::BitFrame out(3, 3);
  out.Set(1, 1, true);
  const p2p::BitFrame before = out;
  const auto status = pong::client::DecodeFrame(RowRuns(10, 2, data), out);
  EXPECT_EQ(status.code(), p2p::StatusCode::kInvalidArgument) << what;
  EXPECT_NE(status.message().find(what), std::string::npos) << status.message();
  EXPECT_EQ(out, before);
  std::string packed = "unchanged";
  auto wire = RowRuns(10, 2, data);
  EXPECT_FALSE(pong::client::TakeFrame(wire, packed).ok());
  EXPECT_EQ(packed, "unchanged");
}

TEST(RowRuns, MalformedDataIsRefusedWithWhatWasWrong) {
  ExpectRefused(std::string("\x01\x02\x00\x00", 4), "length 0");
  ExpectRefused(std::string("\x01\x05\x06\x00", 4), "past the width");
  ExpectRefused(std::string("\x02\x00\x03\x00\x08\x00", 6), "past the width");
  ExpectRefused(std::string("\x01\x02", 2), "truncated");
  ExpectRefused(std::string("\x00", 1), "truncated");
  ExpectRefused(std::string("\x00\x00\x00", 3), "follow the last row");
  ExpectRefused(std::string("\x80\x80\x80\x80\x80\x00\x00", 7), "longer than 5 bytes");
  ExpectRefused(std::string("\x0b", 1), "runs do not fit");
}

TEST(RowRuns, TheByteBoundHoldsForTheWorstRows) {
  // Alternating pixels, starting on: the most runs, each varint a byte.
  p2p::BitFrame frame(300, 4);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 300; x += 2) frame.Set(x, y, true);
  }
  EXPECT_EQ(RoundTrip(frame), frame);
  EXPECT_EQ(pong::server::MaxEncodedFrameBytes(300, 200, pong::v1::FRAME_ENCODING_PACKED_BITS),
            7500u);
  EXPECT_EQ(pong::server::MaxEncodedFrameBytes(300, 200, pong::v1::FRAME_ENCODING_BYTES), 60000u);
}

// Feeds `frames` in order to one RowRunEncoder: each encoding must be EncodeRowRuns's bytes,
// and decode to the frame.
void ExpectSuccessiveFramesAgree(const std::vector<p2p::BitFrame>& frames) {
  pong::server::RowRunEncoder encoder;
  pong::v1::Frame wire;  // reused, as the server reuses a world's observation
  p2p::BitFrame decoded;
  for (size_t i = 0; i < frames.size(); ++i) {
    const p2p::BitFrame& frame = frames[i];
    pong::server::EncodeFrame(frame, pong::v1::FRAME_ENCODING_ROW_RUNS, encoder, wire);
    ASSERT_EQ(wire.data(), Encode(frame, pong::v1::FRAME_ENCODING_ROW_RUNS).data())
        << "frame " << i << ", " << frame.width() << " x " << frame.height();
    ASSERT_TRUE(pong::client::DecodeFrame(wire, decoded).ok()) << "frame " << i;
    ASSERT_EQ(decoded, frame) << "frame " << i;
  }
}

// 600 successive frames of a default world with `pixel_noise` `noise` (seed 7), played with
// random actions and reset when an episode ends.
void PlayFrames(double noise, std::vector<p2p::BitFrame>& frames) {
  pong::world::WorldConfig config;
  config.pixel_noise = noise;
  auto world = pong::world::World::Create(config, 7);
  ASSERT_TRUE(world.ok());
  p2p::Rng rng(11);
  world->Reset();
  for (int t = 0; t < 600; ++t) {
    frames.push_back(world->Render());
    if (world->episode_over()) {
      world->Reset();
    } else {
      world->Step(static_cast<p2p::Action>(rng.UniformInt(3)));
    }
  }
}

TEST(RowRuns, EncodingWhatChangedAgreesOnAWorldsFrames) {
  for (double noise : {0.0, 0.01}) {
    std::vector<p2p::BitFrame> frames;
    ASSERT_NO_FATAL_FAILURE(PlayFrames(noise, frames));
    ExpectSuccessiveFramesAgree(frames);
  }
}

TEST(RowRuns, EncodingWhatChangedAgreesOnRandomChanges) {
  p2p::Rng rng(3);
  std::vector<p2p::BitFrame> frames;
  for (int width : {1, 7, 64, 65, 300, 1000}) {
    p2p::BitFrame frame(width, 9);
    for (int t = 0; t < 40; ++t) {
      // A few pixels flipped, a row span set or cleared, now and then a row of many runs.
      const uint64_t flips = rng.UniformInt(4);
      for (uint64_t k = 0; k < flips; ++k) frame.Flip(rng.UniformInt(frame.pixel_count()));
      const auto y = static_cast<int>(rng.UniformInt(9));
      const auto from = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(width)));
      const auto to = from + static_cast<int>(rng.UniformInt(static_cast<uint64_t>(width - from)));
      for (int x = from; x <= to; ++x) frame.Set(x, y, t % 2 == 0);
      if (t % 13 == 0) {
        const auto row = static_cast<int>(rng.UniformInt(9));
        for (int x = 0; x < width; x += 2) frame.Set(x, row, true);
      }
      frames.push_back(frame);
      if (t % 10 == 0) frames.push_back(frame);  // the same frame again
    }
  }
  frames.emplace_back(300, 200);  // a size change, from a 1000 x 9 frame
  ExpectSuccessiveFramesAgree(frames);
}

// Feeds `frames` to one RowRunEncoder, the first as a key frame and every later one as a delta:
// each delta applied to the previous frame gives the frame, is empty exactly when nothing
// changed and fits the bound, and the encoder's base (the stream's frame) is the frame. Every
// `key_every`-th frame is a key frame instead (Step.full_frame; 1: every frame), EncodeRowRuns's
// bytes whether deltas or key frames came before it.
void ExpectDeltasApply(const std::vector<p2p::BitFrame>& frames, size_t key_every = 0) {
  pong::server::RowRunEncoder encoder;
  pong::v1::Frame wire;  // reused, as the server reuses a world's observation
  for (size_t i = 0; i < frames.size(); ++i) {
    const p2p::BitFrame& frame = frames[i];
    const bool key = i == 0 || (key_every != 0 && i % key_every == 0);
    pong::server::EncodeDeltaFrame(frame, i + 1, key, encoder, wire);
    ASSERT_EQ(wire.number(), i + 1);
    ASSERT_EQ(encoder.base(), frame) << "frame " << i;
    if (key) {
      ASSERT_EQ(wire.encoding(), pong::v1::FRAME_ENCODING_ROW_RUNS) << "frame " << i;
      ASSERT_EQ(wire.data(), Encode(frame, pong::v1::FRAME_ENCODING_ROW_RUNS).data())
          << "frame " << i << ", " << frame.width() << " x " << frame.height();
      continue;
    }
    ASSERT_EQ(wire.encoding(), pong::v1::FRAME_ENCODING_ROW_DELTA) << "frame " << i;
    ASSERT_LE(wire.data().size(),
              pong::server::MaxEncodedFrameBytes(frame.width(), frame.height(),
                                                 pong::v1::FRAME_ENCODING_ROW_DELTA));
    ASSERT_EQ(wire.data().empty(), frame == frames[i - 1]) << "frame " << i;
    const auto applied = pong::testing::ApplyRowDelta(frames[i - 1], wire.data());
    ASSERT_TRUE(applied.ok()) << "frame " << i << ": " << applied.status().message();
    ASSERT_EQ(*applied, frame) << "frame " << i << ", " << frame.width() << " x " << frame.height();
  }
}

TEST(FrameChanges, WhatTheWorldRedrewGivesTheSameBytes) {
  // Encoders told each frame's redrawn rows (FrameChanges::Of the world) write what encoders
  // comparing every row write: ROW_RUNS, and ROW_DELTA with a key frame at each Reset as the
  // server sends them; with and without noise. Now and then a frame is rendered that no encoder
  // sees, so the next one does not follow their base: they compare every row.
  for (double noise : {0.0, 0.01}) {
    pong::world::WorldConfig config;
    config.pixel_noise = noise;
    auto world = pong::world::World::Create(config, 7);
    ASSERT_TRUE(world.ok());
    p2p::Rng rng(11);
    pong::server::RowRunEncoder told_runs, runs, told_deltas, deltas;
    pong::v1::Frame told, plain;
    world->Reset();
    bool key = true;
    for (uint64_t t = 1; t <= 600; ++t) {
      if (t % 97 == 0) world->Render();
      const p2p::BitFrame& frame = world->Render();
      const auto changes = pong::server::FrameChanges::Of(*world);
      pong::server::EncodeFrame(frame, pong::v1::FRAME_ENCODING_ROW_RUNS, told_runs, told, changes);
      pong::server::EncodeFrame(frame, pong::v1::FRAME_ENCODING_ROW_RUNS, runs, plain);
      ASSERT_EQ(told.SerializeAsString(), plain.SerializeAsString()) << "ROW_RUNS frame " << t;
      pong::server::EncodeDeltaFrame(frame, t, key, told_deltas, told, changes);
      pong::server::EncodeDeltaFrame(frame, t, key, deltas, plain);
      ASSERT_EQ(told.SerializeAsString(), plain.SerializeAsString()) << "ROW_DELTA frame " << t;
      ASSERT_EQ(told_deltas.base(), frame) << "frame " << t;
      key = world->episode_over();
      if (key) {
        world->Reset();
      } else {
        world->Step(static_cast<p2p::Action>(rng.UniformInt(3)));
      }
    }
  }
}

TEST(FrameChanges, AreTrustedOnlyForTheFrameAfterTheBase) {
  // The rows outside FrameChanges are not compared (in 64-byte blocks: rows of 1024 pixels are
  // two blocks each): a changed row left out is not listed when the number follows the base's
  // (the world's promise), and is when it does not.
  p2p::BitFrame base(1024, 3);
  p2p::BitFrame next(1024, 3);
  next.Set(4, 1, true);
  pong::world::World::RowRanges row_0;
  row_0.ranges[row_0.count++] = {0, 1};
  pong::server::RowRunEncoder encoder;
  std::string data;
  encoder.Encode(base, data, {5, row_0});
  encoder.EncodeDelta(next, data, {6, row_0});
  EXPECT_EQ(data, "") << "row 1 was not compared";
  encoder.Encode(base, data, {7, row_0});
  encoder.EncodeDelta(next, data, {9, row_0});
  EXPECT_EQ(data, std::string("\x01\x01\x04\x01", 4)) << "frame 9 does not follow 7";
  EXPECT_EQ(encoder.base(), next);
}

TEST(RowDeltaEncoding, AHandWorkedDelta) {
  // 10 x 3: row 0 on at x = 1, 2 and 6; row 1 empty; row 2 all on. Then row 0 loses x = 6
  // and row 2 is cleared: rows 0 and 2 are listed, with skips 0 and 1.
  p2p::BitFrame base(10, 3);
  base.SetRowSpan(0, 1, 2);
  base.Set(6, 0, true);
  base.SetRowSpan(2, 0, 9);
  p2p::BitFrame next(10, 3);
  next.SetRowSpan(0, 1, 2);
  pong::server::RowRunEncoder encoder;
  std::string data;
  encoder.Encode(base, data);
  encoder.EncodeDelta(next, data);
  EXPECT_EQ(data, std::string("\x00\x01\x01\x02\x01\x00", 6));
  encoder.EncodeDelta(next, data);
  EXPECT_EQ(data, "") << "nothing changed";
  EXPECT_EQ(encoder.base(), next);
  encoder.Encode(next, data);  // a key frame after deltas: the whole frame
  EXPECT_EQ(data, std::string("\x01\x01\x02\x00\x00", 5));
}

TEST(RowDeltaEncoding, TheBoundHoldsWhenEveryRowChanges) {
  // Every row of the base off, every row of the frame alternating: every row is listed with
  // width / 2 runs.
  for (int width : {1, 2, 255, 300, 1024}) {
    p2p::BitFrame frame(width, 4);
    for (int y = 0; y < 4; ++y) {
      for (int x = y % 2; x < width; x += 2) frame.Set(x, y, true);
    }
    ExpectDeltasApply({p2p::BitFrame(width, 4), frame, p2p::BitFrame(width, 4)});
  }
  EXPECT_EQ(pong::server::MaxEncodedFrameBytes(300, 200, pong::v1::FRAME_ENCODING_ROW_DELTA),
            200u * 311);
}

TEST(RowDeltaEncoding, DeltasApplyOnAWorldsFrames) {
  for (double noise : {0.0, 0.01}) {
    std::vector<p2p::BitFrame> frames;
    ASSERT_NO_FATAL_FAILURE(PlayFrames(noise, frames));
    ExpectDeltasApply(frames);
    ExpectDeltasApply(frames, /*key_every=*/7);
    ExpectDeltasApply(frames, /*key_every=*/1);
  }
}

TEST(RowDeltaEncoding, DeltasApplyOnRandomChanges) {
  p2p::Rng rng(5);
  for (int width : {1, 7, 20, 63, 64, 65, 300, 1000}) {
    const int height = 1 + static_cast<int>(rng.UniformInt(12));
    std::vector<p2p::BitFrame> frames;
    p2p::BitFrame frame(width, height);
    for (int t = 0; t < 60; ++t) {
      // A few pixels flipped (rows changing inside one 64-bit word and across words), a row
      // span set or cleared, now and then a row of many runs or a row back as it was.
      const uint64_t flips = rng.UniformInt(5);
      for (uint64_t k = 0; k < flips; ++k) frame.Flip(rng.UniformInt(frame.pixel_count()));
      const auto y = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(height)));
      const auto from = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(width)));
      const auto to = from + static_cast<int>(rng.UniformInt(static_cast<uint64_t>(width - from)));
      for (int x = from; x <= to; ++x) frame.Set(x, y, t % 2 == 0);
      if (t % 13 == 0) {
        const auto row = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(height)));
        for (int x = 0; x < width; x += 2) frame.Set(x, row, true);
      }
      if (t % 9 == 0 && !frames.empty()) frame = frames.back();
      frames.push_back(frame);
      if (t % 10 == 0) frames.push_back(frame);  // the same frame again
    }
    ExpectDeltasApply(frames);
  }
}

// A frame whose pixels differ from the base's in two rows only, with an unchanged row between
// them inside one 64-bit word (a 20-pixel-wide frame): only the two rows are listed.
TEST(RowDeltaEncoding, ListsOnlyTheRowsThatDiffer) {
  p2p::BitFrame base(20, 3);
  p2p::BitFrame next = base;
  next.Set(19, 0, true);
  next.Set(0, 2, true);
  pong::server::RowRunEncoder encoder;
  std::string data;
  encoder.Encode(base, data);
  encoder.EncodeDelta(next, data);
  // Row 0: skip 0, one run (19, 1); row 2: skip 1, one run (0, 1).
  EXPECT_EQ(data, std::string("\x00\x01\x13\x01\x01\x01\x00\x01", 8));
}

}  // namespace
