#include "pong/v1/error_codes.h"

#include <array>
#include <utility>

namespace pong::v1 {
namespace {

// Each wire code once; the first row of a status code is its canonical wire code.
constexpr std::array<std::pair<ErrorCode, p2p::StatusCode>, 10> kCodes = {{
    {ERROR_CODE_MALFORMED, p2p::StatusCode::kDataLoss},
    {ERROR_CODE_UNKNOWN_REQUEST, p2p::StatusCode::kUnimplemented},
    {ERROR_CODE_INVALID_ARGUMENT, p2p::StatusCode::kInvalidArgument},
    {ERROR_CODE_VERSION_MISMATCH, p2p::StatusCode::kInvalidArgument},
    {ERROR_CODE_NOT_FOUND, p2p::StatusCode::kNotFound},
    {ERROR_CODE_FAILED_PRECONDITION, p2p::StatusCode::kFailedPrecondition},
    {ERROR_CODE_PERMISSION_DENIED, p2p::StatusCode::kFailedPrecondition},
    {ERROR_CODE_RESOURCE_EXHAUSTED, p2p::StatusCode::kResourceExhausted},
    {ERROR_CODE_TOO_LARGE, p2p::StatusCode::kResourceExhausted},
    {ERROR_CODE_INTERNAL, p2p::StatusCode::kInternal},
}};

}  // namespace

p2p::StatusCode StatusCodeFromErrorCode(ErrorCode code) {
  for (const auto& [wire, status] : kCodes) {
    if (wire == code) return status;
  }
  return p2p::StatusCode::kInternal;
}

ErrorCode ErrorCodeFromStatusCode(p2p::StatusCode code) {
  if (code == p2p::StatusCode::kOk) return ERROR_CODE_UNSPECIFIED;
  for (const auto& [wire, status] : kCodes) {
    if (status == code) return wire;
  }
  return ERROR_CODE_INTERNAL;
}

}  // namespace pong::v1
