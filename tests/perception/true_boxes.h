#pragma once

// The objects of a GetGroundTruth reply as the pixels the world renders, for the networked
// tests that check the agent's trackers against ground truth (world_changes_net_test,
// iteration_net_test).

#include <cmath>

#include "pong/v1/pong.pb.h"

namespace bootstrap::perception::test_support {

// An object's rendered pixels: the true rectangle with the pucks rounded to the pixel.
struct Box {
  int x, y, w, h;
  double cx() const { return x + (w - 1) / 2.0; }
  double cy() const { return y + (h - 1) / 2.0; }
  bool Near(const Box& o) const {  // closer than 2 px (a component may join them)
    return x < o.x + o.w + 2 && o.x < x + w + 2 && y < o.y + o.h + 2 && o.y < y + h + 2;
  }
};

inline Box BoxOf(const pong::v1::TrueObject& o) {
  return {static_cast<int>(std::floor(o.x() + 0.5)), static_cast<int>(std::floor(o.y() + 0.5)),
          static_cast<int>(o.width()), static_cast<int>(o.height())};
}

// Whether `o` of `truth` stands apart: wholly inside the field's columns [1, width - 1) and
// not near any other object, so that its pixels form a component of their own.
inline bool StandsApart(const pong::v1::GroundTruth& truth, const pong::v1::TrueObject& o,
                        int width) {
  const Box b = BoxOf(o);
  if (b.x < 1 || b.x + b.w > width - 1) return false;
  for (const pong::v1::TrueObject& other : truth.objects()) {
    if (other.name() != o.name() && b.Near(BoxOf(other))) return false;
  }
  return true;
}

}  // namespace bootstrap::perception::test_support
