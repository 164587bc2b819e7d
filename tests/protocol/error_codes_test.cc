// The mapping between wire error codes and status codes (pong/v1/error_codes.h): every code
// round-trips, so the server's reply and the client's status agree on what went wrong.

#include "pong/v1/error_codes.h"

#include <gtest/gtest.h>

namespace {

using p2p::StatusCode;
using pong::v1::ErrorCode;
using pong::v1::ErrorCodeFromStatusCode;
using pong::v1::StatusCodeFromErrorCode;

constexpr StatusCode kSentOnTheWire[] = {
    StatusCode::kInvalidArgument, StatusCode::kNotFound,          StatusCode::kFailedPrecondition,
    StatusCode::kDataLoss,        StatusCode::kResourceExhausted, StatusCode::kUnimplemented,
    StatusCode::kInternal,
};

TEST(ErrorCodes, StatusCodesRoundTrip) {
  for (StatusCode code : kSentOnTheWire) {
    const ErrorCode wire = ErrorCodeFromStatusCode(code);
    EXPECT_NE(wire, pong::v1::ERROR_CODE_UNSPECIFIED) << static_cast<int>(code);
    EXPECT_EQ(StatusCodeFromErrorCode(wire), code) << pong::v1::ErrorCode_Name(wire);
  }
}

TEST(ErrorCodes, EveryWireCodeRoundTrips) {
  const auto* values = pong::v1::ErrorCode_descriptor();
  for (int i = 0; i < values->value_count(); ++i) {
    const auto wire = static_cast<ErrorCode>(values->value(i)->number());
    if (wire == pong::v1::ERROR_CODE_UNSPECIFIED) continue;
    const StatusCode code = StatusCodeFromErrorCode(wire);
    EXPECT_NE(code, StatusCode::kOk) << values->value(i)->name();
    // A wire code that shares its status code comes back as that status's canonical code,
    // which means the same status again.
    EXPECT_EQ(StatusCodeFromErrorCode(ErrorCodeFromStatusCode(code)), code)
        << values->value(i)->name();
  }
}

TEST(ErrorCodes, CanonicalWireCodes) {
  EXPECT_EQ(ErrorCodeFromStatusCode(StatusCode::kInvalidArgument),
            pong::v1::ERROR_CODE_INVALID_ARGUMENT);
  EXPECT_EQ(ErrorCodeFromStatusCode(StatusCode::kResourceExhausted),
            pong::v1::ERROR_CODE_RESOURCE_EXHAUSTED);
  EXPECT_EQ(ErrorCodeFromStatusCode(StatusCode::kFailedPrecondition),
            pong::v1::ERROR_CODE_FAILED_PRECONDITION);
  EXPECT_EQ(StatusCodeFromErrorCode(pong::v1::ERROR_CODE_VERSION_MISMATCH),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(StatusCodeFromErrorCode(pong::v1::ERROR_CODE_TOO_LARGE),
            StatusCode::kResourceExhausted);
  EXPECT_EQ(StatusCodeFromErrorCode(pong::v1::ERROR_CODE_PERMISSION_DENIED),
            StatusCode::kFailedPrecondition);
}

TEST(ErrorCodes, CodesWithoutAWireForm) {
  EXPECT_EQ(ErrorCodeFromStatusCode(StatusCode::kOk), pong::v1::ERROR_CODE_UNSPECIFIED);
  EXPECT_EQ(ErrorCodeFromStatusCode(StatusCode::kUnavailable), pong::v1::ERROR_CODE_INTERNAL);
  EXPECT_EQ(StatusCodeFromErrorCode(pong::v1::ERROR_CODE_UNSPECIFIED), StatusCode::kInternal);
  EXPECT_EQ(StatusCodeFromErrorCode(static_cast<ErrorCode>(99)), StatusCode::kInternal);
}

}  // namespace
