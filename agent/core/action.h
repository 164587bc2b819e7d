#pragma once

// The agent's motor signal: three actions that move both paddles together (paper Fig. 2).

#include <array>
#include <cstdint>
#include <string_view>

namespace bootstrap {

// The agent's one action type (the perception's babbling, the learners and the world port
// all use it). An action converts to and from its index with ActionIndex/ActionFromIndex.
enum class Action : uint8_t { kUp = 0, kDown = 1, kSteady = 2 };
inline constexpr int kNumActions = 3;

// Per-action values, e.g. Q_s(b) for the three actions, indexed by ActionIndex().
using ActionValues = std::array<double, kNumActions>;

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

}  // namespace bootstrap
