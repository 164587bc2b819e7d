#include "web/log.h"

#include "metrics/json_log.h"

namespace pong::web {

p2p::Status UseLogFormat(const std::string& format) {
  // Created before the format is set, which then applies to it.
  if (format == "json") pong::metrics::LogToStderr("pong-web");
  return pong::metrics::SetLogFormat(format);
}

void Log(LogLevel level, std::string_view message) {
  using pong::metrics::LineLevel;
  // pong-web's notes stay on stderr beside its warnings, where its "serving" line is read.
  pong::metrics::LogLine(level == LogLevel::kInfo      ? LineLevel::kNote
                         : level == LogLevel::kWarning ? LineLevel::kWarning
                                                       : LineLevel::kError,
                         "pong-web", message, pong::metrics::NoteStream::kStderr);
}

}  // namespace pong::web
