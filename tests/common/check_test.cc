// P2P_CHECK and P2P_CHECK_MSG: a broken invariant aborts with where and what failed.
#include "pong/common/check.h"

#include <gtest/gtest.h>

namespace {

TEST(Check, APassingCheckDoesNothingAndEvaluatesItsConditionOnce) {
  int evaluations = 0;
  P2P_CHECK(++evaluations == 1);
  P2P_CHECK_MSG(++evaluations == 2, "counted");
  EXPECT_EQ(evaluations, 2);
}

TEST(Check, IsOneStatementInAnUnbracedIfElse) {
  bool reached_else = false;
  if (reached_else)
    P2P_CHECK(false);
  else
    reached_else = true;
  EXPECT_TRUE(reached_else);
}

TEST(CheckDeathTest, AFailedCheckAbortsNamingFileLineAndCondition) {
  const int width = -1;
  EXPECT_DEATH(P2P_CHECK(width > 0), "check_test\\.cc:[0-9]+: CHECK failed: width > 0");
}

TEST(CheckDeathTest, AFailedCheckMsgAddsItsMessage) {
  const int width = -1;
  EXPECT_DEATH(P2P_CHECK_MSG(width > 0, "the frame width"),
               "check_test\\.cc:[0-9]+: CHECK failed: width > 0 \\(the frame width\\)");
}

}  // namespace
