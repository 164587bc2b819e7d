#pragma once

// pong-web's own lines on stderr: "pong-web: MESSAGE" as text, or, after
// UseLogFormat("json") (--log-format json), one JSON object per line through
// metrics/json_log.h's LogLine, as every long-running program of the project writes them,
// logger "pong-web".

#include <string>
#include <string_view>

#include "pong/common/status.h"

namespace pong::web {

enum class LogLevel { kInfo, kWarning, kError };

// "text" (the default) or "json"; kInvalidArgument naming any other.
p2p::Status UseLogFormat(const std::string& format);

// One line. Thread-safe.
void Log(LogLevel level, std::string_view message);

}  // namespace pong::web
