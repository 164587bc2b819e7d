#include "agent/perception/tracker.h"

#include <gtest/gtest.h>

#include <vector>

#include "agent/perception/components.h"
#include "agent/perception/tracker_set.h"
#include "tests/perception/hand_frames.h"

namespace bootstrap::perception {
namespace {

constexpr int kW = 300;
constexpr int kH = 200;

using test_support::FillRect;

TrackerSet::Params Params() {
  TrackerSet::Params p;
  p.frame_width = kW;
  p.frame_height = kH;
  return p;
}

// Hand-made frames of a puck (4 x 4) and a left paddle (4 x 30), labelled for the set.
class Scene {
 public:
  std::vector<Component> Frame(const std::vector<std::array<int, 4>>& rects) {
    p2p::BitFrame f(kW, kH);
    for (const auto& r : rects) FillRect(f, r[0], r[1], r[2], r[3]);
    return labeler_.Label(f);
  }

 private:
  ComponentLabeler labeler_;
};

const Tracker* Find(const TrackerSet& set, int id) {
  for (const Tracker& t : set.trackers()) {
    if (t.id() == id) return &t;
  }
  return nullptr;
}

// A puck moving right 3 px/step, invisible for `gap` steps, then seen where it would be.
void RunGap(int gap, bool expect_same) {
  Scene scene;
  TrackerSet set(Params());
  int x = 100;
  for (int t = 0; t < 5; ++t, x += 3) set.Update(scene.Frame({{x, 50, 4, 4}}));
  ASSERT_EQ(set.trackers().size(), 1u);
  const int id = set.trackers()[0].id();
  for (int t = 0; t < gap; ++t, x += 3) set.Update(scene.Frame({}));
  if (gap <= 2) {
    ASSERT_NE(Find(set, id), nullptr) << "lost after " << gap << " steps";
    EXPECT_EQ(Find(set, id)->missed_steps(), gap);
  } else {
    EXPECT_EQ(Find(set, id), nullptr) << "survived " << gap << " steps";
  }
  set.Update(scene.Frame({{x, 50, 4, 4}}));
  ASSERT_EQ(set.trackers().size(), 1u);
  EXPECT_EQ(set.trackers()[0].id() == id, expect_same);
  EXPECT_EQ(set.trackers()[0].missed_steps(), 0);
}

TEST(TrackerSet, ReacquiresAfterOneStepWithoutSupport) { RunGap(1, true); }
TEST(TrackerSet, ReacquiresAfterTwoStepsWithoutSupport) { RunGap(2, true); }
TEST(TrackerSet, RetiresAfterThreeStepsWithoutSupport) { RunGap(3, false); }

TEST(TrackerSet, DoesNotReacquireBeyondDelta) {
  Scene scene;
  TrackerSet set(Params());
  set.Update(scene.Frame({{100, 50, 4, 4}}));
  set.Update(scene.Frame({}));
  set.Update(scene.Frame({{130, 50, 4, 4}}));  // 30 px away: a new object
  ASSERT_EQ(set.trackers().size(), 2u);
  EXPECT_EQ(set.trackers()[0].missed_steps(), 2);
}

// The threshold is on the Euclidean distance: exactly delta (12 px) along an axis associates,
// a px more does not, and a diagonal step within delta on each axis but beyond it in all
// does not either.
TEST(TrackerSet, DeltaIsTheEuclideanDistanceInclusive) {
  struct Case {
    int dx;
    int dy;
    bool same;
  };
  for (const Case& step : {Case{12, 0, true}, Case{0, -12, true}, Case{13, 0, false},
                           Case{8, 8, true}, Case{9, 9, false}, Case{-7, 9, true}}) {
    SCOPED_TRACE(::testing::Message() << "step " << step.dx << "," << step.dy);
    Scene scene;
    TrackerSet set(Params());
    set.Update(scene.Frame({{100, 50, 4, 4}}));
    set.Update(scene.Frame({{100 + step.dx, 50 + step.dy, 4, 4}}));
    EXPECT_EQ(set.trackers().size(), step.same ? 1u : 2u);
  }
}

TEST(TrackerSet, MovingPuckGetsDynamicXAndYAndStaticShape) {
  Scene scene;
  TrackerSet set(Params());
  double x = 100;
  double y = 50;
  for (int t = 0; t < 30; ++t, x += 3, y += 0.4) {
    set.Update(scene.Frame({{static_cast<int>(x), static_cast<int>(y), 4, 4}}));
  }
  ASSERT_EQ(set.trackers().size(), 1u);
  const Tracker& t = set.trackers()[0];
  EXPECT_TRUE(t.dynamic_percepts().Contains(Percept::kX));
  EXPECT_TRUE(t.dynamic_percepts().Contains(Percept::kY));
  EXPECT_TRUE(t.static_percepts().Contains(Percept::kArea));
  EXPECT_TRUE(t.static_percepts().Contains(Percept::kPerimeter));
  EXPECT_EQ(t.clean_observations(), 30);
}

TEST(TrackerSet, PuckTouchingPaddleLosesNeitherAndChangesNoPaddlePercept) {
  Scene scene;
  TrackerSet set(Params());
  // Paddle at columns 10-13 resting, puck coming left at 3 px/step, touching at x = 14
  // for one frame, then bouncing back.
  const int xs[] = {32, 29, 26, 23, 20, 17, 14, 17, 20, 23, 26};
  for (int x : xs) set.Update(scene.Frame({{10, 85, 4, 30}, {x, 95, 4, 4}}));
  ASSERT_EQ(set.trackers().size(), 2u);
  const Tracker& paddle = set.trackers()[0];
  const Tracker& puck = set.trackers()[1];
  EXPECT_EQ(paddle.id(), 0);
  EXPECT_EQ(puck.id(), 1);
  EXPECT_TRUE(paddle.dynamic_percepts().empty()) << "merge leaked into the paddle";
  EXPECT_DOUBLE_EQ(paddle.values()[static_cast<size_t>(Percept::kX)], 11.5);
  EXPECT_DOUBLE_EQ(paddle.values()[static_cast<size_t>(Percept::kArea)], 120);
  EXPECT_TRUE(puck.dynamic_percepts().Contains(Percept::kX));
  EXPECT_FALSE(puck.dynamic_percepts().Contains(Percept::kArea));
  EXPECT_DOUBLE_EQ(puck.values()[static_cast<size_t>(Percept::kX)], 27.5);
}

TEST(TrackerSet, PuckClippedAtTheEdgeKeepsItsShapeStatic) {
  Scene scene;
  TrackerSet set(Params());
  for (int x = 278; x < 300; x += 3) set.Update(scene.Frame({{x, 60, 4, 4}}));
  ASSERT_EQ(set.trackers().size(), 1u);
  const Tracker& t = set.trackers()[0];
  EXPECT_EQ(t.last_support(), SupportKind::kClipped);
  EXPECT_TRUE(t.static_percepts().Contains(Percept::kArea));
  EXPECT_TRUE(t.static_percepts().Contains(Percept::kPerimeter));
  EXPECT_DOUBLE_EQ(t.values()[static_cast<size_t>(Percept::kArea)], 16);
  EXPECT_DOUBLE_EQ(t.values()[static_cast<size_t>(Percept::kX)], 299);  // visible part
}

TEST(TrackerSet, OneFrameShapeNoiseIsNotAChange) {
  Scene scene;
  TrackerSet set(Params());
  for (int t = 0; t < 20; ++t) {
    std::vector<std::array<int, 4>> rects = {{100, 50, 4, 4}};
    if (t % 2 == 1)
      rects.push_back({104, 49, 1, 1});  // a noise pixel at a corner, every other frame
    set.Update(scene.Frame(rects));
  }
  ASSERT_EQ(set.trackers().size(), 1u);
  EXPECT_TRUE(set.trackers()[0].dynamic_percepts().empty());
}

TEST(TrackerSet, SustainedShapeChangeIsDynamic) {
  Scene scene;
  TrackerSet set(Params());
  for (int t = 0; t < 20; ++t) set.Update(scene.Frame({{100, 50, 4 + t / 5, 4 + t / 5}}));
  ASSERT_EQ(set.trackers().size(), 1u);
  EXPECT_TRUE(set.trackers()[0].dynamic_percepts().Contains(Percept::kArea));
}

TEST(TrackerSet, NoisyFirstFrameDoesNotBecomeTheReference) {
  Scene scene;
  TrackerSet set(Params());
  // First frame: two noise pixels stuck to the puck (perimeter 24, not 16); then clean.
  set.Update(scene.Frame({{100, 50, 4, 4}, {104, 49, 1, 1}, {99, 54, 1, 1}}));
  for (int t = 0; t < 20; ++t) set.Update(scene.Frame({{100, 50, 4, 4}}));
  ASSERT_EQ(set.trackers().size(), 1u);
  EXPECT_TRUE(set.trackers()[0].dynamic_percepts().empty());
}

TEST(TrackerSet, MergedFirstFrameDoesNotMakeThePaddleMove) {
  Scene scene;
  TrackerSet set(Params());
  // The first frame shows the puck against the paddle: one component, no tracker yet.
  set.Update(scene.Frame({{10, 85, 4, 30}, {14, 95, 4, 4}}));
  for (int x = 17; x < 50; x += 3) set.Update(scene.Frame({{10, 85, 4, 30}, {x, 95, 4, 4}}));
  const Tracker& paddle = set.trackers()[0];
  EXPECT_EQ(paddle.id(), 0);
  EXPECT_TRUE(paddle.dynamic_percepts().empty());
  EXPECT_DOUBLE_EQ(paddle.values()[static_cast<size_t>(Percept::kX)], 11.5);
}

TEST(TrackerSet, NoiseStuckToAPaddleNearALostTrackerIsNotAMerge) {
  Scene scene;
  TrackerSet set(Params());
  set.Update(scene.Frame({{286, 85, 4, 30}, {280, 95, 4, 4}}));
  set.Update(scene.Frame({{286, 85, 4, 30}, {277, 95, 4, 4}}));
  // The puck vanishes; a noise pixel on each side widens the paddle's box by 2.
  set.Update(scene.Frame({{286, 85, 4, 30}, {285, 90, 1, 1}, {290, 100, 1, 1}}));
  EXPECT_EQ(set.trackers()[0].last_support(), SupportKind::kClean);
}

TEST(TrackerSet, TwoCandidatesGoToTheirNearestTrackers) {
  Scene scene;
  TrackerSet set(Params());
  set.Update(scene.Frame({{100, 50, 4, 4}, {110, 50, 4, 4}}));
  set.Update(scene.Frame({{102, 50, 4, 4}, {112, 50, 4, 4}}));
  ASSERT_EQ(set.trackers().size(), 2u);
  EXPECT_DOUBLE_EQ(set.trackers()[0].values()[0], 103.5);
  EXPECT_DOUBLE_EQ(set.trackers()[1].values()[0], 113.5);
}

TEST(TrackerSet, ClearRetiresEveryTrackerWhenKeepingThem) {
  Scene scene;
  TrackerSet::Params p = Params();
  p.keep_retired = true;
  TrackerSet set(p);
  set.Update(scene.Frame({{100, 50, 4, 4}}));
  set.Clear();
  EXPECT_TRUE(set.trackers().empty());
  ASSERT_EQ(set.retired().size(), 1u);
  set.Update(scene.Frame({{100, 50, 4, 4}}));
  EXPECT_EQ(set.trackers()[0].id(), 1);  // ids are never reused
}

}  // namespace
}  // namespace bootstrap::perception
