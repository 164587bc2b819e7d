// pong-web's parser of the page's commands (web/viewer_command.h) on arbitrary WebSocket text:
// it never crashes, and every input is either a command or refused with a message that says
// what to send instead.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "pong/common/check.h"
#include "web/viewer_command.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  for (int sources : {1, 3}) {
    auto command = pong::web::ParseViewerCommand(text, sources);
    if (command.ok()) {
      using Kind = pong::web::ViewerCommand::Kind;
      // A command about a world names one; create names only a source, ack neither.
      const bool names_world = command->kind != Kind::kCreate && command->kind != Kind::kAck;
      P2P_CHECK(!names_world || command->world.world_id != 0);
      P2P_CHECK(command->kind == Kind::kAck || command->frames == 0);
      P2P_CHECK(command->world.source >= 0 && command->world.source < sources);
    } else {
      P2P_CHECK(command.status().message().starts_with("bad command: "));
    }
  }
  return 0;
}
