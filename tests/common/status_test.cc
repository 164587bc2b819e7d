// Status and Result<T>: recoverable failures as values, and the bug of reading a value that
// is not there.
#include "pong/common/status.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <utility>

namespace p2p {
namespace {

Result<int> ParsePositive(int n) {
  if (n <= 0) return InvalidArgument("n must be positive, got " + std::to_string(n));
  return n;
}

TEST(Status, DefaultIsOkWithNoMessage) {
  const Status status;
  EXPECT_TRUE(status.ok());
  EXPECT_EQ(status.code(), StatusCode::kOk);
  EXPECT_EQ(status.message(), "");
  EXPECT_TRUE(Status::Ok().ok());
}

TEST(Status, HelpersCarryTheirCodeAndMessage) {
  const std::pair<Status, StatusCode> cases[] = {
      {InvalidArgument("bad width"), StatusCode::kInvalidArgument},
      {NotFound("bad width"), StatusCode::kNotFound},
      {FailedPrecondition("bad width"), StatusCode::kFailedPrecondition},
      {Unavailable("bad width"), StatusCode::kUnavailable},
      {Status(StatusCode::kDataLoss, "bad width"), StatusCode::kDataLoss},
  };
  for (const auto& [status, code] : cases) {
    EXPECT_FALSE(status.ok());
    EXPECT_EQ(status.code(), code);
    EXPECT_EQ(status.message(), "bad width");
  }
}

TEST(Result, HoldsAValue) {
  Result<int> result = ParsePositive(3);
  ASSERT_TRUE(result.ok());
  EXPECT_TRUE(result.status().ok());
  EXPECT_EQ(result.value(), 3);
  EXPECT_EQ(*result, 3);
  *result = 4;
  EXPECT_EQ(result.value(), 4);
}

TEST(Result, HoldsAnErrorWithItsMessage) {
  const Result<int> result = ParsePositive(-2);
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(result.status().message(), "n must be positive, got -2");
}

TEST(Result, ArrowReachesTheValue) {
  Result<std::string> result(std::string("pong"));
  EXPECT_EQ(result->size(), 4u);
  result->append(".v1");
  EXPECT_EQ(*result, "pong.v1");
}

TEST(Result, AMoveOnlyValueMovesOut) {
  Result<std::unique_ptr<int>> result(std::make_unique<int>(9));
  std::unique_ptr<int> owned = std::move(result).value();
  ASSERT_NE(owned, nullptr);
  EXPECT_EQ(*owned, 9);
}

TEST(ResultDeathTest, ValueOfAnErrorIsABugThatNamesTheError) {
  const Result<int> result = ParsePositive(0);
  EXPECT_DEATH((void)result.value(), "CHECK failed: ok\\(\\) \\(n must be positive, got 0\\)");
}

TEST(ResultDeathTest, BuildingAnErrorResultFromOkIsABug) {
  EXPECT_DEATH((void)Result<int>{Status::Ok()}, "Result built from an OK status");
}

}  // namespace
}  // namespace p2p
