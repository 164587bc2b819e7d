#pragma once

// Action: the one motor signal of Pong (docs/world.md, "Actions"), shared by the world, the
// client library and the agent. Both paddles move together: up (towards row 0), down, or not
// at all. The enumerators are the actions' indices, 0 to kNumActions - 1; on the wire an action
// is its pong.v1.Action, converted in one place (pong/v1/action_codec.h).

#include <cstdint>
#include <string_view>

namespace p2p {

enum class Action : uint8_t { kUp = 0, kDown = 1, kSteady = 2 };
inline constexpr int kNumActions = 3;

constexpr int ActionIndex(Action a) { return static_cast<int>(a); }
// `index` in [0, kNumActions).
constexpr Action ActionFromIndex(int index) { return static_cast<Action>(index); }

// "up", "down" or "steady".
constexpr std::string_view ActionName(Action a) {
  switch (a) {
    case Action::kUp:
      return "up";
    case Action::kDown:
      return "down";
    case Action::kSteady:
      return "steady";
  }
  return "?";
}

}  // namespace p2p
