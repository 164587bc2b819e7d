#pragma once

// Checks of the tools' numeric flags whose error names the flag and its bound, e.g.
// "--trials must be at least 1 (got 0)". CLI11's PositiveNumber and NonNegativeNumber print
// the range of a double ("Value 0 not in range 0.000000 to 1797...") even for an integer flag.
// Header-only (CLI11 is), for the tools; not installed with the client library.

#include <CLI/CLI.hpp>

#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <string>

namespace pong::client {

namespace number_checks_detail {

// CLI11 throws a check's message as "<flag>: <message>"; the messages below begin with this,
// so that ReadableFlagErrors can join them to the flag as one sentence.
inline constexpr const char kLead[] = "must be ";

inline bool ParseWhole(const std::string& text, long long& out) {
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, out);
  return ec == std::errc() && ptr == end;
}

inline bool ParseReal(const std::string& text, double& out) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(text.c_str(), &end);
  return errno == 0 && end == text.c_str() + text.size();
}

inline std::string Shown(double value) { return CLI::detail::to_string(value); }

}  // namespace number_checks_detail

// A whole number of at least `min` (for int flags: counts of trials, episodes, jobs, ...).
inline CLI::Validator WholeAtLeast(long long min) {
  namespace d = number_checks_detail;
  return CLI::Validator(
      [min](std::string& text) -> std::string {
        long long value = 0;
        if (!d::ParseWhole(text, value)) {
          return std::string(d::kLead) + "a whole number of at least " + std::to_string(min) +
                 " (got '" + text + "')";
        }
        if (value < min) {
          return std::string(d::kLead) + "at least " + std::to_string(min) + " (got " + text + ")";
        }
        return "";
      },
      min == 0 ? "NONNEGATIVE" : (min == 1 ? "POSITIVE" : ">= " + std::to_string(min)));
}

// A whole number from 0 to 2^64 - 1 (for uint64_t flags such as seeds, which CLI11 would
// otherwise take "-1" into as 2^64 - 1).
inline CLI::Validator UnsignedWhole() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        unsigned long long value = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, value);
        if (ec != std::errc() || ptr != end) {
          return std::string(number_checks_detail::kLead) +
                 "a whole number from 0 to 18446744073709551615 (got '" + text + "')";
        }
        return "";
      },
      "NONNEGATIVE");
}

// A number of at least `min` (for real flags, e.g. seconds).
inline CLI::Validator RealAtLeast(double min) {
  namespace d = number_checks_detail;
  return CLI::Validator(
      [min](std::string& text) -> std::string {
        double value = 0;
        if (!d::ParseReal(text, value)) {
          return std::string(d::kLead) + "a number of at least " + d::Shown(min) + " (got '" +
                 text + "')";
        }
        if (!(value >= min)) {
          return std::string(d::kLead) + "at least " + d::Shown(min) + " (got " + text + ")";
        }
        return "";
      },
      min == 0 ? "NONNEGATIVE" : ">= " + d::Shown(min));
}

// A number in [min, max].
inline CLI::Validator RealBetween(double min, double max) {
  namespace d = number_checks_detail;
  return CLI::Validator(
      [min, max](std::string& text) -> std::string {
        double value = 0;
        if (!d::ParseReal(text, value) || !(value >= min && value <= max)) {
          return std::string(d::kLead) + "between " + d::Shown(min) + " and " + d::Shown(max) +
                 " (got '" + text + "')";
        }
        return "";
      },
      "[" + d::Shown(min) + " - " + d::Shown(max) + "]");
}

// Prints the errors of the checks above as "--trials must be at least 1 (got 0)" instead of
// CLI11's "--trials: must be at least 1 (got 0)"; every other error as CLI11 prints it.
inline void ReadableFlagErrors(CLI::App& app) {
  app.failure_message([](const CLI::App* failed, const CLI::Error& e) {
    std::string text = CLI::FailureMessage::simple(failed, e);
    const std::string joint = std::string(": ") + number_checks_detail::kLead;
    if (const auto at = text.find(joint); at != std::string::npos) text.erase(at, 1);
    return text;
  });
}

}  // namespace pong::client
