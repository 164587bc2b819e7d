// bootstrap-agent's numeric flags: a value out of range is refused before anything runs, with
// a message that names the flag and its bound (not CLI11's range of a double), and the
// command's exit status says it failed.

#include <string>

#include <gtest/gtest.h>

#include "tests/support/tool_run.h"

namespace {

using pong::testing::RunTool;

struct BadFlag {
  std::string args;     // after the binary's name
  std::string message;  // what the user must be told
};

class RefusedFlag : public ::testing::TestWithParam<BadFlag> {};

TEST_P(RefusedFlag, NamesTheFlagAndItsBound) {
  const auto run = RunTool(std::string(BOOTSTRAP_AGENT_BINARY) + " " + GetParam().args + " 2>&1");
  EXPECT_NE(run.exit_status, 0);
  EXPECT_NE(run.output.find(GetParam().message), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("not in range"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("e+308"), std::string::npos) << run.output;
}

INSTANTIATE_TEST_SUITE_P(
    EveryCommand, RefusedFlag,
    ::testing::Values(
        BadFlag{"experiment fig5 --trials 0", "--trials must be at least 1 (got 0)"},
        BadFlag{"experiment fig5 --episodes 0", "--episodes must be at least 1 (got 0)"},
        BadFlag{"experiment fig5 --jobs 0", "--jobs must be at least 1 (got 0)"},
        BadFlag{"experiment fig5 --batch -2", "--batch must be at least 1 (got -2)"},
        BadFlag{"experiment fig5 --trials 2.5",
                "--trials must be a whole number of at least 1 (got '2.5')"},
        BadFlag{"experiment fig5 --seed -1",
                "--seed must be a whole number from 0 to 18446744073709551615 (got '-1')"},
        BadFlag{"experiment fig5 --server-wait -1", "--server-wait must be at least 0 (got -1)"},
        BadFlag{"train --episodes 0", "--episodes must be at least 1 (got 0)"},
        BadFlag{"train --eval-episodes 0", "--eval-episodes must be at least 1 (got 0)"},
        BadFlag{"train --redundancy-share 1.5",
                "--redundancy-share must be between 0 and 1 (got '1.5')"},
        BadFlag{"random --episodes 0", "--episodes must be at least 1 (got 0)"},
        BadFlag{"perceive --episodes -1", "--episodes must be at least 0 (got -1)"}));

TEST(Flags, OtherErrorsKeepCli11sWording) {
  const auto run = RunTool(std::string(BOOTSTRAP_AGENT_BINARY) + " experiment fig7 2>&1");
  EXPECT_NE(run.exit_status, 0);
  EXPECT_NE(run.output.find("experiment: fig7 not in"), std::string::npos) << run.output;
}

}  // namespace
