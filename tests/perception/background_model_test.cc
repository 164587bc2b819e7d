#include "agent/perception/background_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "agent/perception/babbler.h"
#include "agent/perception/perception_config.h"
#include "pong/common/rng.h"
#include "server/world/world.h"

namespace bootstrap::perception {
namespace {

TEST(BackgroundModel, ModeKeepsPixelsOnInMostFrames) {
  BackgroundModel model(20, 10, 8);
  p2p::BitFrame wall(20, 10);
  wall.SetRowSpan(0, 0, 19);
  for (int t = 0; t < 5; ++t) {
    p2p::BitFrame f = wall;
    f.Set(t, 5, true);               // a mover: on in one frame each
    if (t < 3) f.Set(10, 5, true);   // on in 3 of 5 frames: mode on
    if (t < 2) f.Set(11, 5, true);   // on in 2 of 5 frames: mode off
    if (t == 0) f.Set(3, 0, false);  // a wall pixel missing once
    model.Observe(f);
  }
  EXPECT_EQ(model.frames(), 5);
  EXPECT_EQ(model.on_count(10, 5), 3u);
  p2p::BitFrame expected = wall;
  expected.Set(10, 5, true);
  EXPECT_EQ(model.Mode(), expected);
}

TEST(BackgroundModel, TieIsOff) {
  BackgroundModel model(8, 8, 8);
  p2p::BitFrame on(8, 8);
  on.Set(4, 4, true);
  model.Observe(on);
  model.Observe(p2p::BitFrame(8, 8));
  EXPECT_FALSE(model.Mode().Get(4, 4));
}

// A pixel on in most frames but off for a long stretch is a mover at rest (a paddle against a
// wall), not background; one off for single frames (pixel noise) stays background.
TEST(BackgroundModel, LongOffRunIsNotBackground) {
  BackgroundModel model(4, 1, 3);
  for (int t = 0; t < 20; ++t) {
    p2p::BitFrame f(4, 1);
    f.Set(0, 0, t % 5 != 0);        // off in single frames: background
    f.Set(1, 0, t < 8 || t >= 12);  // on in 16 of 20, off 4 in a row: not
    f.Set(2, 0, t >= 3);            // off in the first 3 frames only: background
    f.Set(3, 0, t < 16);            // off in the last 4 frames: not
    model.Observe(f);
  }
  EXPECT_EQ(model.longest_off_run(0, 0), 1u);
  EXPECT_EQ(model.longest_off_run(1, 0), 4u);
  EXPECT_EQ(model.longest_off_run(2, 0), 3u);
  EXPECT_EQ(model.longest_off_run(3, 0), 4u);
  p2p::BitFrame expected(4, 1);
  expected.Set(0, 0, true);
  expected.Set(2, 0, true);
  EXPECT_EQ(model.Mode(), expected);
}

// The votes counted pixel by pixel, frame by frame: an independent reference for the model's
// counts, off runs and mode.
class PerPixelVotes {
 public:
  PerPixelVotes(int width, int height, int max_off_run)
      : width_(width),
        height_(height),
        max_off_run_(static_cast<uint32_t>(max_off_run)),
        on_(static_cast<size_t>(width) * height, 0),
        last_on_end_(on_.size(), 0),
        longest_off_(on_.size(), 0) {}

  void Observe(p2p::BitFrameView frame) {
    const auto now = static_cast<uint32_t>(frames_);
    for (int y = 0; y < height_; ++y) {
      for (int x = 0; x < width_; ++x) {
        if (!frame.Get(x, y)) continue;
        const size_t i = Index(x, y);
        ++on_[i];
        longest_off_[i] = std::max(longest_off_[i], now - last_on_end_[i]);
        last_on_end_[i] = now + 1;
      }
    }
    ++frames_;
  }
  int frames() const { return frames_; }
  uint32_t on_count(int x, int y) const { return on_[Index(x, y)]; }
  uint32_t longest_off_run(int x, int y) const {
    return std::max(longest_off_[Index(x, y)],
                    static_cast<uint32_t>(frames_) - last_on_end_[Index(x, y)]);
  }
  bool Tie(int x, int y) const { return 2 * on_count(x, y) == static_cast<uint32_t>(frames_); }
  bool Mode(int x, int y) const {
    return 2 * on_count(x, y) > static_cast<uint32_t>(frames_) &&
           longest_off_run(x, y) <= max_off_run_;
  }

 private:
  size_t Index(int x, int y) const { return static_cast<size_t>(y) * width_ + x; }
  int width_;
  int height_;
  uint32_t max_off_run_;
  int frames_ = 0;
  std::vector<uint32_t> on_;
  std::vector<uint32_t> last_on_end_;
  std::vector<uint32_t> longest_off_;
};

// What the decisions of Mode() hinged on, over the frames compared: ties of the vote, and off
// runs exactly at the limit (on in most frames, so the run alone decides).
struct EdgeCases {
  int ties = 0;
  int at_limit = 0;
};

// Every pixel's count, longest off run and mode the same as the reference's.
void ExpectSameVotes(const BackgroundModel& model, const PerPixelVotes& want, int width, int height,
                     int max_off_run, EdgeCases& cases) {
  ASSERT_EQ(model.frames(), want.frames());
  const p2p::BitFrame mode = model.Mode();
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      ASSERT_EQ(model.on_count(x, y), want.on_count(x, y)) << "pixel " << x << "," << y;
      ASSERT_EQ(model.longest_off_run(x, y), want.longest_off_run(x, y))
          << "pixel " << x << "," << y;
      ASSERT_EQ(mode.Get(x, y), want.Mode(x, y)) << "pixel " << x << "," << y;
      if (want.Tie(x, y)) ++cases.ties;
      if (2 * want.on_count(x, y) > static_cast<uint32_t>(want.frames()) &&
          want.longest_off_run(x, y) == static_cast<uint32_t>(max_off_run)) {
        ++cases.at_limit;
      }
    }
  }
}

// Random frames whose pixels are on with their own probability (some near a tie, some on in
// most frames with off runs around the limit), with whole rows on or off now and then, on
// sizes whose pixels do and do not fill the last 64-bit word; compared after every frame.
TEST(BackgroundModel, SameVotesAsPixelByPixelOnRandomFrames) {
  p2p::Rng rng(11);
  const int sizes[][2] = {{37, 11}, {64, 4}, {129, 3}, {300, 7}, {1, 50}};
  for (const auto& size : sizes) {
    const int width = size[0];
    const int height = size[1];
    for (const int max_off_run : {0, 2, 5}) {
      SCOPED_TRACE(::testing::Message()
                   << width << "x" << height << " max_off_run " << max_off_run);
      std::vector<double> p(static_cast<size_t>(width) * height);
      for (double& pi : p) {
        const double choices[] = {0.0, 0.5, 0.7, 0.9, 1.0};
        pi = choices[rng.UniformInt(5)];
      }
      BackgroundModel model(width, height, max_off_run);
      PerPixelVotes want(width, height, max_off_run);
      EdgeCases cases;
      for (int t = 0; t < 40; ++t) {
        p2p::BitFrame frame(width, height);
        for (int y = 0; y < height; ++y) {
          for (int x = 0; x < width; ++x) {
            frame.Set(x, y, rng.Bernoulli(p[static_cast<size_t>(y) * width + x]));
          }
        }
        if (rng.Bernoulli(0.2)) {
          const int y = static_cast<int>(rng.UniformInt(static_cast<uint64_t>(height)));
          for (int x = 0; x < width; ++x) frame.Set(x, y, t % 2 == 0);
        }
        model.Observe(frame);
        want.Observe(frame);
        ExpectSameVotes(model, want, width, height, max_off_run, cases);
        if (HasFatalFailure()) return;
      }
      EXPECT_GT(cases.ties, 0);
      EXPECT_GT(cases.at_limit, 0);
    }
  }
}

// The padding bits after the last pixel of a frame are not pixels, whatever they hold.
TEST(BackgroundModel, PaddingBitsDoNotVote) {
  BackgroundModel model(5, 3, 8);  // 15 pixels in 2 bytes: the last bit is padding
  const std::vector<uint8_t> padded = {0x00, 0x01};
  for (int t = 0; t < 3; ++t) model.Observe(p2p::BitFrameView(5, 3, padded));
  EXPECT_EQ(model.Mode(), p2p::BitFrame(5, 3));
  EXPECT_EQ(model.on_count(4, 2), 0u);
}

// The frames of the learning period: babbling play on the default world, clean and with
// pixel noise (single-frame flips of static pixels), the paddles resting against the walls.
TEST(BackgroundModel, SameVotesAsPixelByPixelOnFramesOfPlay) {
  for (const double noise : {0.0, 0.001}) {
    SCOPED_TRACE(::testing::Message() << "pixel_noise " << noise);
    pong::world::WorldConfig wc;
    wc.pixel_noise = noise;
    pong::world::World world = pong::world::World::Create(wc, 5).value();
    const int max_off_run = PerceptionConfig{}.background_max_off_run;
    BackgroundModel model(wc.width, wc.height, max_off_run);
    PerPixelVotes want(wc.width, wc.height, max_off_run);
    EdgeCases cases;
    p2p::Rng rng(6);
    Babbler babbler(wc.height, 0.125, 0.5);
    world.Reset();
    for (int i = 0; i < 600; ++i) {
      p2p::BitFrame frame;
      world.Render(frame);
      model.Observe(frame);
      want.Observe(frame);
      if (i % 50 == 49) {
        ExpectSameVotes(model, want, wc.width, wc.height, max_off_run, cases);
        if (HasFatalFailure()) return;
      }
      if (world.episode_over()) {
        world.Reset();
        babbler.BeginEpisode();
      } else {
        world.Step(babbler.Next(Babbler::TrackingActions(), rng));
      }
    }
  }
}

}  // namespace
}  // namespace bootstrap::perception
