// Runs a command line through the shell (popen) and collects what it prints to stdout, for
// tests of the project's command-line tools (pong-load, pong-bench, pong-conformance); append
// "2>&1" to the command to collect stderr too.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace pong::testing {

struct ToolRun {
  int exit_status = -1;  // the tool's exit status; -1 when it did not exit normally
  std::string output;
};

inline ToolRun RunTool(const std::string& command) {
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

}  // namespace pong::testing
