#pragma once

// --log-format text|json for the long-running programs: json makes every spdlog line one JSON
// object, {"time": "2026-12-23T23:41:07.123456Z", "level": "warn", "logger": "...",
// "message": "..."}, time in UTC, the message escaped, for log collectors.

#include <string>

#include "pong/common/status.h"

namespace pong::metrics {

// Applies `format` ("text", the default pattern, or "json") to every spdlog logger, present
// and future. kInvalidArgument for another name.
p2p::Status SetLogFormat(const std::string& format);

// Whether SetLogFormat("json") was applied: programs then send their own stderr lines through
// spdlog too.
bool JsonLogFormat();

// `text` as the contents of a JSON string (quotes, backslashes and control characters
// escaped).
std::string JsonEscape(const std::string& text);

}  // namespace pong::metrics
