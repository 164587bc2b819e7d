// pong-load against the real server: many concurrent clients, each on its own connection and
// world, all get their own replies (none crossed, none lost) and every level reports steps.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cstdio>
#include <sstream>
#include <string>

#include "tests/support/test_client.h"

namespace {

struct ToolRun {
  int exit_status = -1;
  std::string output;
};

ToolRun RunTool(const std::string& command) {
  ToolRun run;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return run;
  char buffer[4096];
  size_t n = 0;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) run.output.append(buffer, n);
  const int status = pclose(pipe);
  run.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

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
