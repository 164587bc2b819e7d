// pong-keygen PREFIX: a CURVE key pair for pong-server or one of its clients, PREFIX.key (the
// secret key, mode 0600) and PREFIX.pub (the public key to hand to the other side).

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "pong/keys/curve_key.h"

int main(int argc, char** argv) try {
  std::string prefix;
  CLI::App app{
      "pong-keygen: writes a CURVE key pair, PREFIX.key (secret, mode 0600) and PREFIX.pub "
      "(public). The server's pair goes to pong-server --curve-secret-key PREFIX.key and its "
      "clients' --server-public-key PREFIX.pub; a client's pair to its --client-secret-key "
      "PREFIX.key and the server's --authorized-keys (see docs/SECURITY.md)"};
  app.add_option("PREFIX", prefix, "Path prefix of the two files, e.g. keys/server")->required();
  CLI11_PARSE(app, argc, argv);

  auto pair = pong::keys::GenerateKeyPair();
  if (!pair.ok()) {
    fmt::print(stderr, "pong-keygen: {}\n", pair.status().message());
    return 1;
  }
  if (auto s = pong::keys::WriteKeyPair(prefix, *pair); !s.ok()) {
    fmt::print(stderr, "pong-keygen: {}\n", s.message());
    return 1;
  }
  fmt::print("{}.key (secret, keep it private) and {}.pub (public): {}\n", prefix, prefix,
             pair->public_key);
  return 0;
} catch (const std::exception& e) {  // the libraries' (ZeroMQ, CLI11, JSON), not ours
  std::fprintf(stderr, "pong-keygen: %s\n", e.what());
  return 1;
}
