#pragma once

// --log-format text|json for the long-running programs: json makes every spdlog line one JSON
// object, {"time": "2026-12-23T23:41:07.123456Z", "level": "warn", "logger": "...",
// "message": "..."}, time in UTC, the message escaped, for log collectors.

#include <string>
#include <string_view>

#include "pong/common/status.h"

namespace pong::metrics {

// Applies `format` ("text", the default pattern, or "json") to every spdlog logger, present
// and future. kInvalidArgument for another name.
p2p::Status SetLogFormat(const std::string& format);

// Whether SetLogFormat("json") was applied: programs then send their own stderr lines through
// spdlog too.
bool JsonLogFormat();

// A program's own lines besides its spdlog ones, in the chosen format. Text: a warning or an
// error goes to stderr as "PROGRAM: MESSAGE", a note (progress, a result) to stdout as
// MESSAGE. Json: one spdlog record at that level with MESSAGE.
enum class LineLevel { kNote, kWarning, kError };
void LogLine(LineLevel level, std::string_view program, std::string_view message);

// `text` as the contents of a JSON string (quotes, backslashes and control characters
// escaped).
std::string JsonEscape(const std::string& text);

}  // namespace pong::metrics
