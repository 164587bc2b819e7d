#pragma once

// Status and Result<T>: recoverable failures as values (bad config, unparseable input, a server
// that does not answer). Broken invariants use P2P_CHECK instead.

#include <string>
#include <utility>
#include <variant>

#include "pong/common/check.h"

namespace p2p {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,     // the caller passed a bad value; the message names it
  kNotFound,            // e.g. an unknown world id
  kFailedPrecondition,  // e.g. step on a finished episode
  kUnavailable,         // nothing answered at an endpoint, or it timed out
  kDataLoss,            // bytes that do not parse
  kResourceExhausted,   // a size or count limit
  kUnimplemented,       // an unknown request kind
  kInternal,            // a bug on the other side
};

// A success or an error with a code and a message a person can act on.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgument(std::string m) {
  return {StatusCode::kInvalidArgument, std::move(m)};
}
inline Status NotFound(std::string m) { return {StatusCode::kNotFound, std::move(m)}; }
inline Status FailedPrecondition(std::string m) {
  return {StatusCode::kFailedPrecondition, std::move(m)};
}
inline Status Unavailable(std::string m) { return {StatusCode::kUnavailable, std::move(m)}; }
inline Status DataLoss(std::string m) { return {StatusCode::kDataLoss, std::move(m)}; }

// A value of type T or an error Status. Accessing value() of an error is a bug (CHECK).
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : data_(std::move(value)) {}        // NOLINT: implicit by design
  Result(Status status) : data_(std::move(status)) {  // NOLINT: implicit by design
    P2P_CHECK_MSG(!std::get<Status>(data_).ok(), "Result built from an OK status");
  }

  bool ok() const { return std::holds_alternative<T>(data_); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(data_);
  }
  T& value() & {
    P2P_CHECK_MSG(ok(), status().message().c_str());
    return std::get<T>(data_);
  }
  const T& value() const& {
    P2P_CHECK_MSG(ok(), status().message().c_str());
    return std::get<T>(data_);
  }
  T&& value() && {
    P2P_CHECK_MSG(ok(), status().message().c_str());
    return std::get<T>(std::move(data_));
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Status> data_;
};

}  // namespace p2p
