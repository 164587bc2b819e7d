#pragma once

// The commands a page sends pong-web over its WebSocket, one JSON text message each
// (docs/WEB.md, "The WebSocket"):
//   {"cmd": "watch",   "world": "<id>", "source": <n>}   start receiving a world's frames
//   {"cmd": "unwatch", "world": "<id>", "source": <n>}   stop
//   {"cmd": "ack", "frames": <n>}   n more of the frames sent have been drawn (a page that
//                                   sends acks gets at most a window of frames in flight)
// and, obeyed only by a gateway started with --allow-control:
//   {"cmd": "create", "source": <n>, "tick_rate_hz": <hz>}   a real-time world to play
//   {"cmd": "act", "world": "<id>", "source": <n>, "action": "up"|"down"|"steady"}
// "world" is the decimal id as a string (a 64-bit id does not fit a JavaScript number; an
// integer up to 2^53 is accepted too); "source" is the index of the --server/--stream pair,
// 0 when absent. Anything else is refused with a message that names what was wrong.

#include <cstdint>
#include <string_view>

#include "pong/common/action.h"
#include "pong/common/status.h"

namespace pong::web {

// Largest command pong-web reads; a longer text message is refused.
inline constexpr size_t kMaxCommandBytes = 4096;

// One world of one source (the n-th --server/--stream pair).
struct WorldRef {
  int source = 0;
  uint64_t world_id = 0;
  // clang-tidy 14 takes the 0 that a defaulted <=> is compared with for a null pointer.
  auto operator<=>(const WorldRef&) const = default;  // NOLINT(modernize-use-nullptr)
};

// A created world's tick rate: the default and the largest a page may ask for.
inline constexpr double kDefaultPlayTickRateHz = 60;
inline constexpr double kMaxPlayTickRateHz = 240;

struct ViewerCommand {
  enum class Kind { kWatch, kUnwatch, kAck, kCreate, kAct };
  Kind kind = Kind::kWatch;
  WorldRef world;                                // kCreate: only its source; kAck: none
  uint64_t frames = 0;                           // kAck
  double tick_rate_hz = kDefaultPlayTickRateHz;  // kCreate, in (0, kMaxPlayTickRateHz]
  p2p::Action action = p2p::Action::kSteady;     // kAct

  // Whether the command controls a world (needs --allow-control).
  bool controls() const { return kind == Kind::kCreate || kind == Kind::kAct; }
};

// The command's name as the page sends it ("watch", ...).
std::string_view CommandName(ViewerCommand::Kind kind);

// Parses one command; `sources` is the number of --stream endpoints. kInvalidArgument naming
// the fault: not JSON, not an object, over kMaxCommandBytes, an unknown "cmd", a missing or
// malformed "world", a "source" out of range, a "tick_rate_hz" out of range, an unknown
// "action", an ack whose "frames" is not an integer >= 0.
p2p::Result<ViewerCommand> ParseViewerCommand(std::string_view text, int sources);

}  // namespace pong::web
