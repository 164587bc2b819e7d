// world_holder: a client process for the disconnect tests. Connects to --server, creates
// --worlds worlds, prints each world id on its own line of standard output, then waits
// (stepping nothing) until it is killed.

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>

#include "pong/client/client.h"

int main(int argc, char** argv) try {
  std::string endpoint;
  int worlds = 1;
  CLI::App app{"world_holder: creates worlds on a pong-server, prints their ids, then waits"};
  app.add_option("--server", endpoint, "The server's request endpoint")->required();
  app.add_option("--worlds", worlds, "Worlds to create")->check(CLI::Range(1, 1024));
  CLI11_PARSE(app, argc, argv);

  auto client = pong::client::Client::Connect(endpoint);
  if (!client.ok()) {
    std::fprintf(stderr, "world_holder: %s\n", client.status().message().c_str());
    return 1;
  }
  for (int i = 0; i < worlds; ++i) {
    auto spec = client->CreateWorld({}, static_cast<uint64_t>(i) + 1);
    if (!spec.ok()) {
      std::fprintf(stderr, "world_holder: %s\n", spec.status().message().c_str());
      return 1;
    }
    std::printf("%llu\n", static_cast<unsigned long long>(spec->world_id()));
  }
  std::fflush(stdout);
  while (true) pause();
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "world_holder: %s\n", e.what());
  return 1;
}
