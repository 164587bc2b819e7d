#include "metrics/json_log.h"

#include <fmt/format.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <cstdio>
#include <memory>

namespace pong::metrics {
namespace {

std::atomic<bool> json_format{false};

// The pattern flag %* : the message, JSON-escaped.
class EscapedMessage final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& message, const std::tm&,
              spdlog::memory_buf_t& out) override {
    const std::string escaped =
        JsonEscape(std::string(message.payload.data(), message.payload.size()));
    out.append(escaped.data(), escaped.data() + escaped.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<EscapedMessage>();
  }
};

}  // namespace

std::string JsonEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          out += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
        } else {
          out += c;
        }
    }
  }
  return out;
}

p2p::Status SetLogFormat(const std::string& format) {
  if (format == "text") return p2p::Status::Ok();
  if (format != "json") {
    return p2p::InvalidArgument("--log-format must be 'text' or 'json', got '" + format + "'");
  }
  auto formatter = std::make_unique<spdlog::pattern_formatter>(spdlog::pattern_time_type::utc);
  formatter->add_flag<EscapedMessage>('*').set_pattern(
      R"({"time":"%Y-%m-%dT%H:%M:%S.%fZ","level":"%l","logger":"%n","message":"%*"})");
  spdlog::set_formatter(std::move(formatter));
  json_format = true;
  return p2p::Status::Ok();
}

bool JsonLogFormat() { return json_format; }

void LogToStderr(const std::string& program) {
  spdlog::set_default_logger(spdlog::stderr_logger_mt(program));
}

void LogLine(LineLevel level, std::string_view program, std::string_view message,
             NoteStream notes) {
  if (json_format) {
    const auto spd = level == LineLevel::kNote      ? spdlog::level::info
                     : level == LineLevel::kWarning ? spdlog::level::warn
                                                    : spdlog::level::err;
    spdlog::log(spd, "{}", message);
    return;
  }
  if (level == LineLevel::kNote && notes == NoteStream::kStdout) {
    fmt::print("{}\n", message);
    std::fflush(stdout);
  } else {
    fmt::print(stderr, "{}: {}\n", program, message);
    std::fflush(stderr);
  }
}

}  // namespace pong::metrics
