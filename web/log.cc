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
  if (!pong::metrics::JsonLogFormat()) {
    fmt::print(stderr, "pong-web: {}\n", message);
    std::fflush(stderr);
    return;
  }
  switch (level) {
    case LogLevel::kInfo:
      spdlog::info("{}", message);
      break;
    case LogLevel::kWarning:
      spdlog::warn("{}", message);
      break;
    case LogLevel::kError:
      spdlog::error("{}", message);
      break;
  }
  spdlog::default_logger()->flush();
}

}  // namespace pong::web
