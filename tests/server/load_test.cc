// pong-load against the real server: many concurrent clients, each on its own connection and
// world, all get their own replies (none crossed, none lost) and every level reports steps.

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "tests/support/test_client.h"
#include "tests/support/tool_run.h"

namespace {

using pong::testing::RunTool;
using pong::testing::ToolRun;

TEST(Load, ConcurrentClientsGetOnlyTheirOwnReplies) {
  auto server = pong::testing::StartServer();
  const ToolRun run = RunTool(std::string(PONG_LOAD_BINARY) + " --server " + server.endpoint() +
                              " --clients 4,48 --seconds 0.5");
  ASSERT_EQ(run.exit_status, 0) << run.output;
  EXPECT_NE(run.output.find("crossed=0 errors=0"), std::string::npos) << run.output;
  std::istringstream lines(run.output);
  std::string header;
  std::getline(lines, header);
  for (const int clients : {4, 48}) {
    int count = 0;
    double steps_per_second = 0;
    ASSERT_TRUE(lines >> count >> steps_per_second) << run.output;
    EXPECT_EQ(count, clients);
    EXPECT_GT(steps_per_second, 0) << run.output;
    std::string rest;
    std::getline(lines, rest);
  }
  EXPECT_TRUE(server.Alive());
}

}  // namespace
