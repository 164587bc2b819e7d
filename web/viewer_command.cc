#include "web/viewer_command.h"

#include <fmt/format.h>

#include <charconv>
#include <nlohmann/json.hpp>
#include <string>

namespace pong::web {
namespace {

constexpr std::string_view kUsage =
    R"(; send {"cmd": "watch", "world": "<id>", "source": 0} or "unwatch" with the same fields)"
    R"(, {"cmd": "ack", "frames": <n>} after drawing n frames (and, with --allow-control,)"
    R"( "create" and "act"))";

p2p::Status Refuse(std::string what) {
  return p2p::InvalidArgument(fmt::format("bad command: {}{}", what, kUsage));
}

p2p::Result<uint64_t> WorldId(const nlohmann::json& value) {
  uint64_t id = 0;
  if (value.is_string()) {
    const auto& text = value.get_ref<const std::string&>();
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), id);
    if (text.empty() || error != std::errc() || end != text.data() + text.size()) {
      return Refuse(
          fmt::format("\"world\" must be a decimal world id, got \"{}\"", text.substr(0, 40)));
    }
  } else if (value.is_number_unsigned() && value.get<uint64_t>() <= (uint64_t{1} << 53)) {
    id = value.get<uint64_t>();
  } else {
    return Refuse("\"world\" must be the world id as a string of digits");
  }
  if (id == 0) return Refuse("world id 0 is never a world");
  return id;
}

}  // namespace

std::string_view CommandName(ViewerCommand::Kind kind) {
  switch (kind) {
    case ViewerCommand::Kind::kWatch:
      return "watch";
    case ViewerCommand::Kind::kUnwatch:
      return "unwatch";
    case ViewerCommand::Kind::kAck:
      return "ack";
    case ViewerCommand::Kind::kCreate:
      return "create";
    case ViewerCommand::Kind::kAct:
      return "act";
  }
  return "";
}

p2p::Result<ViewerCommand> ParseViewerCommand(std::string_view text, int sources) {
  if (text.size() > kMaxCommandBytes) {
    return Refuse(fmt::format("{} bytes, more than the {} a command may have", text.size(),
                              kMaxCommandBytes));
  }
  const auto json = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (json.is_discarded()) return Refuse("not JSON");
  if (!json.is_object()) return Refuse("not a JSON object");
  const auto cmd = json.find("cmd");
  if (cmd == json.end() || !cmd->is_string()) return Refuse("no \"cmd\" string");
  ViewerCommand command;
  bool known = false;
  for (auto kind :
       {ViewerCommand::Kind::kWatch, ViewerCommand::Kind::kUnwatch, ViewerCommand::Kind::kAck,
        ViewerCommand::Kind::kCreate, ViewerCommand::Kind::kAct}) {
    if (*cmd == CommandName(kind)) {
      command.kind = kind;
      known = true;
    }
  }
  if (!known) {
    return Refuse(fmt::format("unknown command \"{}\" (known: watch, unwatch, ack, create, act)",
                              cmd->get_ref<const std::string&>().substr(0, 40)));
  }
  if (command.kind == ViewerCommand::Kind::kAck) {
    const auto frames = json.find("frames");
    if (frames == json.end() || !frames->is_number_unsigned()) {
      return Refuse(
          R"("frames" of an ack must be an integer >= 0, the frames drawn since the last ack)");
    }
    command.frames = frames->get<uint64_t>();
  } else if (command.kind == ViewerCommand::Kind::kCreate) {
    if (const auto rate = json.find("tick_rate_hz"); rate != json.end()) {
      if (!rate->is_number() || !(rate->get<double>() > 0) ||
          rate->get<double>() > kMaxPlayTickRateHz) {
        return Refuse(
            fmt::format("\"tick_rate_hz\" must be a number in (0, {}]", kMaxPlayTickRateHz));
      }
      command.tick_rate_hz = rate->get<double>();
    }
  } else {
    const auto world = json.find("world");
    if (world == json.end()) return Refuse("no \"world\"");
    auto id = WorldId(*world);
    if (!id.ok()) return id.status();
    command.world.world_id = *id;
  }
  if (command.kind == ViewerCommand::Kind::kAct) {
    const auto action = json.find("action");
    if (action == json.end() || !action->is_string()) {
      return Refuse(R"(no "action" string ("up", "down" or "steady"))");
    }
    if (*action == "up") {
      command.action = p2p::Action::kUp;
    } else if (*action == "down") {
      command.action = p2p::Action::kDown;
    } else if (*action == "steady") {
      command.action = p2p::Action::kSteady;
    } else {
      return Refuse(fmt::format(R"(unknown action "{}" (known: up, down, steady))",
                                action->get_ref<const std::string&>().substr(0, 40)));
    }
  }
  if (const auto source = json.find("source"); source != json.end()) {
    if (!source->is_number_integer() || source->get<int64_t>() < 0 ||
        source->get<int64_t>() >= sources) {
      return Refuse(
          fmt::format("\"source\" must be an integer in [0, {}) (one per --stream)", sources));
    }
    command.world.source = source->get<int>();
  }
  return command;
}

}  // namespace pong::web
