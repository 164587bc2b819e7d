// The one conversion of actions to and from the wire (pong/v1/action_codec.h): every action
// round-trips, and a request's bad value is refused with a message naming the valid ones.

#include "pong/v1/action_codec.h"

#include <gtest/gtest.h>

namespace {

using p2p::Action;
using pong::v1::ActionFromProto;
using pong::v1::ActionToProto;

TEST(ActionCodec, EveryActionRoundTripsAsItsWireValue) {
  EXPECT_EQ(ActionToProto(Action::kUp), pong::v1::ACTION_UP);
  EXPECT_EQ(ActionToProto(Action::kDown), pong::v1::ACTION_DOWN);
  EXPECT_EQ(ActionToProto(Action::kSteady), pong::v1::ACTION_STEADY);
  for (int i = 0; i < p2p::kNumActions; ++i) {
    const Action action = p2p::ActionFromIndex(i);
    const auto back = ActionFromProto(ActionToProto(action));
    ASSERT_TRUE(back.ok()) << p2p::ActionName(action);
    EXPECT_EQ(*back, action);
  }
}

TEST(ActionCodec, UnspecifiedAndOutOfRangeValuesAreRefused) {
  for (int wire : {static_cast<int>(pong::v1::ACTION_UNSPECIFIED), 4, 99, -1}) {
    const auto action = ActionFromProto(wire);
    ASSERT_FALSE(action.ok()) << wire;
    EXPECT_EQ(action.status().code(), p2p::StatusCode::kInvalidArgument);
    EXPECT_NE(action.status().message().find("action " + std::to_string(wire)), std::string::npos);
    EXPECT_NE(action.status().message().find("ACTION_STEADY (3)"), std::string::npos);
  }
}

}  // namespace
