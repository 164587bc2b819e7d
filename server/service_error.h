#pragma once

// ServiceError and ServiceResult<T>: how a request handler of WorldService fails. A handler
// returns what went wrong; WorldService writes it into the reply's Error in one place (and
// counts it). The wire code of a failure is decided here:
//  - a failure of the domain (a p2p::Status from the codec or the world) takes its wire code
//    from the one mapping of pong/v1/error_codes.h (ServiceError::From);
//  - the failures the wire tells apart within one status code (TOO_LARGE beside
//    RESOURCE_EXHAUSTED, VERSION_MISMATCH beside INVALID_ARGUMENT, PERMISSION_DENIED beside
//    FAILED_PRECONDITION, MALFORMED, UNKNOWN_REQUEST) are built with their wire code.

#include <optional>
#include <string>
#include <utility>
#include <variant>

#include "pong/common/check.h"
#include "pong/common/status.h"
#include "pong/v1/error_codes.h"
#include "pong/v1/pong.pb.h"

namespace pong::server {

// A failed request: the wire's error code and a message a person can act on.
struct ServiceError {
  pong::v1::ErrorCode code = pong::v1::ERROR_CODE_INTERNAL;
  std::string message;

  // A failed domain status as the wire reports it (`status` must not be OK).
  static ServiceError From(const p2p::Status& status) {
    return {pong::v1::ErrorCodeFromStatusCode(status.code()), status.message()};
  }
};

// Success (nullopt) or the failure of a handler that answers nothing else.
using ServiceStatus = std::optional<ServiceError>;

// A value of type T, or the failure that stopped the handler from making one.
template <typename T>
class [[nodiscard]] ServiceResult {
 public:
  ServiceResult(T value) : data_(std::move(value)) {}             // NOLINT: implicit by design
  ServiceResult(ServiceError error) : data_(std::move(error)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(data_); }
  T& value() {
    P2P_CHECK_MSG(ok(), "ServiceResult::value of a failure");
    return std::get<T>(data_);
  }
  ServiceError& error() {
    P2P_CHECK_MSG(!ok(), "ServiceResult::error of a success");
    return std::get<ServiceError>(data_);
  }

 private:
  std::variant<T, ServiceError> data_;
};

}  // namespace pong::server
