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

// For a program whose stdout carries its output (pong-view's text frames) or that keeps its
// lines on stderr (pong-web): the default spdlog logger, named `program`, writes to stderr, so
// the JSON records do too. Call before SetLogFormat.
void LogToStderr(const std::string& program);

// A program's own lines besides its spdlog ones, in the chosen format. Text: a warning or an
// error goes to stderr as "PROGRAM: MESSAGE"; a note (progress, a result) to stdout as MESSAGE,
// or with NoteStream::kStderr to stderr as the warnings are. Json: one spdlog record at that
// level with MESSAGE.
enum class LineLevel { kNote, kWarning, kError };
enum class NoteStream { kStdout, kStderr };
void LogLine(LineLevel level, std::string_view program, std::string_view message,
             NoteStream notes = NoteStream::kStdout);

// `text` as the contents of a JSON string (quotes, backslashes and control characters
// escaped).
std::string JsonEscape(const std::string& text);

}  // namespace pong::metrics
