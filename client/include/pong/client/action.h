#pragma once

// The three actions of pong.v1, in the protocol's index order.

#include <cstdint>

namespace pong::client {

// Both paddles move together: up (towards row 0), down, or not at all. On the wire the value
// is the index + 1 (pong.v1.Action; 0 is the rejected UNSPECIFIED).
enum class Action : uint8_t { kUp = 0, kDown = 1, kSteady = 2 };
inline constexpr int kNumActions = 3;

}  // namespace pong::client
