// pong-conformance: runs the pong.v1 conformance suite against a server and prints one line
// per check, then "N passed, N failed"; exits 1 when a check failed.

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cstdio>

#include "client/conformance/conformance_suite.h"
#include "pong/keys/curve_key.h"

int main(int argc, char** argv) try {
  pong::conformance::ConformanceOptions options;
  std::string stream;
  CLI::App app{
      "pong-conformance: checks that a server at ENDPOINT speaks pong.v1 "
      "(handshake, worlds, steps, errors, determinism, stream)"};
  app.add_option("--server", options.endpoint, "The server's request endpoint")
      ->capture_default_str();
  app.add_option("--stream", stream,
                 "The server's frame stream endpoint (omit to skip the "
                 "stream checks)");
  app.add_option("--timeout-ms", options.timeout_ms, "Longest wait for any reply")
      ->capture_default_str()
      ->check(CLI::Range(1, 600000));
  app.add_option("--max-worlds", options.max_worlds,
                 "The server's open-world limit, if known: check that one more is refused")
      ->check(CLI::Range(1, 100000));
  app.add_option("--only", options.only,
                 "Run only the checks whose name starts with one of these, after the "
                 "handshake (--only handshake.version_1: a health probe that opens no world)");
  std::string server_public_key_file;
  std::string client_secret_key_file;
  auto* server_key = app.add_option("--server-public-key", server_public_key_file,
                                    "CURVE: the server's public key file (its PREFIX.pub)");
  auto* client_key = app.add_option("--client-secret-key", client_secret_key_file,
                                    "CURVE: this client's secret key file (PREFIX.key)");
  server_key->needs(client_key);
  client_key->needs(server_key);
  CLI11_PARSE(app, argc, argv);
  if (!stream.empty()) options.stream_endpoint = stream;
  if (!server_public_key_file.empty()) {
    auto server_public = pong::keys::ReadKeyFile(server_public_key_file, "--server-public-key");
    auto client_secret = pong::keys::ReadKeyFile(client_secret_key_file, "--client-secret-key");
    for (const auto* key : {&server_public, &client_secret}) {
      if (!key->ok()) {
        fmt::print(stderr, "pong-conformance: {}\n", key->status().message());
        return 2;
      }
    }
    auto client_public = pong::keys::PublicKeyOf(*client_secret);
    if (!client_public.ok()) {
      fmt::print(stderr, "pong-conformance: --client-secret-key: {}\n",
                 client_public.status().message());
      return 2;
    }
    options.curve = {*server_public, *client_public, *client_secret};
  }

  int passed = 0;
  int failed = 0;
  int skipped = 0;
  pong::conformance::RunConformance(options, [&](const pong::conformance::CheckResult& r) {
    if (r.skipped) {
      ++skipped;
      fmt::print("SKIP {} ({})\n", r.name, r.detail);
    } else if (r.passed) {
      ++passed;
      fmt::print("PASS {}\n", r.name);
    } else {
      ++failed;
      fmt::print("FAIL {}: {}\n", r.name, r.detail);
    }
    std::fflush(stdout);
  });
  fmt::print("{} passed, {} failed{}\n", passed, failed,
             skipped > 0 ? fmt::format(", {} skipped", skipped) : "");
  return failed == 0 ? 0 : 1;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-conformance: %s\n", e.what());
  return 1;
}
