#include "web/log.h"

#include <fmt/format.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>

#include "metrics/json_log.h"

namespace pong::web {

p2p::Status UseLogFormat(const std::string& format) {
  if (format == "json") {
    // Created before the format is set, which then applies to it: stderr, as the text lines.
    spdlog::set_default_logger(spdlog::stderr_logger_mt("pong-web"));
  }
  return pong::metrics::SetLogFormat(format);
}

void Log(LogLevel level, std::string_view message) {
  using pong::metrics::LineLevel;
  if (level == LogLevel::kInfo && !pong::metrics::JsonLogFormat()) {
    // pong-web's notes stay on stderr beside its warnings, where its "serving" line is read.
    fmt::print(stderr, "pong-web: {}\n", message);
    std::fflush(stderr);
    return;
  }
  pong::metrics::LogLine(level == LogLevel::kInfo      ? LineLevel::kNote
                         : level == LogLevel::kWarning ? LineLevel::kWarning
                                                       : LineLevel::kError,
                         "pong-web", message);
}

}  // namespace pong::web
