// bootstrap-agent: a bootstrapping agent that learns Pong from pixels over pong.v1.
// `bootstrap-agent <command> --help` documents each command.

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "agent/cli/commands.h"
#include "client/flags/number_checks.h"
#include "metrics/json_log.h"

int main(int argc, char** argv) try {
  CLI::App app{
      "bootstrap-agent: from pixels to policies. Connects to a pong-server (--server) "
      "or starts one embedded in this process"};
  app.require_subcommand(1);
  pong::client::ReadableFlagErrors(app);
  bool verbose = false;
  std::string log_format = "text";
  app.add_flag("-v,--verbose", verbose, "Log what the embedded server and the agent do");
  app.add_option("--log-format", log_format,
                 "Log lines as text or as one JSON object per line (for log collectors)")
      ->capture_default_str()
      ->check(CLI::IsMember({"text", "json"}));
  app.parse_complete_callback([&verbose, &log_format] {
    spdlog::set_level(verbose ? spdlog::level::info : spdlog::level::warn);
    (void)pong::metrics::SetLogFormat(log_format);  // the flag's check admits valid names only
  });
  bootstrap::cli::AddRandomCommand(app);
  bootstrap::cli::AddPerceiveCommand(app);
  bootstrap::cli::AddTrainCommand(app);
  bootstrap::cli::AddExperimentCommand(app);
  bootstrap::cli::AddMergeCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return 0;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "bootstrap-agent: %s\n", e.what());
  return 1;
}
