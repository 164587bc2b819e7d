#include "agent/perception/object_discovery.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "agent/perception/components.h"
#include "agent/perception/tracker_set.h"
#include "tests/perception/hand_frames.h"

namespace bootstrap::perception {
namespace {

using test_support::FillRect;

// Trackers of hand-made episodes: `movers` blobs (3x3, 4x4, ...) moving diagonally and 2x10
// bars moving vertically at the given columns.
std::vector<Tracker> Episodes(const std::vector<int>& bar_columns, int movers, int episodes) {
  TrackerSet::Params p;
  p.frame_width = 200;
  p.frame_height = 100;
  p.keep_retired = true;
  TrackerSet set(p);
  ComponentLabeler labeler;
  for (int e = 0; e < episodes; ++e) {
    set.Clear();
    for (int t = 0; t < 40; ++t) {
      p2p::BitFrame f(200, 100);
      for (int x : bar_columns) FillRect(f, x, 20 + (t + e) % 30, 2, 10);
      for (int m = 0; m < movers; ++m) FillRect(f, 60 + 2 * t, 10 + 30 * m + t / 2, 3 + m, 3 + m);
      set.Update(labeler.Label(f));
    }
  }
  set.Clear();
  return set.retired();
}

std::vector<std::string> Names(const std::vector<ObjectModel>& objects) {
  std::vector<std::string> names;
  names.reserve(objects.size());
  for (const ObjectModel& o : objects) names.push_back(o.name);
  return names;
}

std::vector<std::string> VariableNames(const std::vector<ObjectModel>& objects) {
  std::vector<std::string> names;
  for (const SurfaceVariable& v : SurfaceVariablesOf(objects)) names.push_back(v.name);
  return names;
}

TEST(DiscoverObjects, NamesAndOrdersObjectsFromTheirPercepts) {
  // Bars listed right to left: the order comes from their static x, not from the input.
  const std::vector<Tracker> trackers = Episodes({180, 30}, 1, 5);
  const std::vector<ObjectModel> objects = DiscoverObjects(trackers, 200, 200, {});
  EXPECT_EQ(Names(objects), (std::vector<std::string>{"l", "r", "p"}));
  EXPECT_EQ(VariableNames(objects), (std::vector<std::string>{"y_l", "y_r", "x_p", "y_p"}));
  EXPECT_DOUBLE_EQ(objects[0].values[static_cast<size_t>(Percept::kX)], 30.5);
  EXPECT_DOUBLE_EQ(objects[1].values[static_cast<size_t>(Percept::kX)], 180.5);
  EXPECT_DOUBLE_EQ(objects[2].values[static_cast<size_t>(Percept::kArea)], 9);
  EXPECT_NEAR(objects[2].presence, 1.0, 1e-9);
}

TEST(DiscoverObjects, RepeatedKindsGetNumericSuffixes) {
  const std::vector<Tracker> trackers = Episodes({20, 40}, 2, 5);
  const std::vector<ObjectModel> objects = DiscoverObjects(trackers, 200, 200, {});
  // Movers by decreasing area: the 4x4 one is "p".
  EXPECT_EQ(Names(objects), (std::vector<std::string>{"l", "l2", "p", "p2"}));
  EXPECT_DOUBLE_EQ(objects[2].values[static_cast<size_t>(Percept::kArea)], 16);
}

TEST(DiscoverObjects, TransientTrackersAreNotObjects) {
  const std::vector<Tracker> trackers = Episodes({30}, 0, 1);  // 40 frames of one bar
  // Over 400 frames the bar was present for only 10% of them.
  EXPECT_TRUE(DiscoverObjects(trackers, 400, 200, {}).empty());
  EXPECT_EQ(DiscoverObjects(trackers, 40, 200, {}).size(), 1u);
}

}  // namespace
}  // namespace bootstrap::perception
