#pragma once

// The command-line side of a client's CURVE keys, one definition for every tool with a
// --server (pong-replay, pong-step-rate, pong-view, bootstrap-agent): the two flags naming
// pong-keygen's files, and loading them into ClientOptions. Header-only (CLI11 is), for the
// tools; not installed with the client library.

#include <CLI/CLI.hpp>

#include <string>

#include "pong/client/client.h"
#include "pong/common/status.h"

namespace pong::client {

// The key files of --server-public-key and --client-secret-key (both empty = plain).
struct CurveKeyFiles {
  std::string server_public_key;
  std::string client_secret_key;
};

// Adds --server-public-key and --client-secret-key to `command`, filling `files`.
inline void AddCurveKeyFlags(CLI::App& command, CurveKeyFiles& files) {
  command.add_option("--server-public-key", files.server_public_key,
                     "CURVE: the server's public key file (its PREFIX.pub; docs/SECURITY.md)");
  command.add_option("--client-secret-key", files.client_secret_key,
                     "CURVE: this client's secret key file (PREFIX.key of pong-keygen)");
}

// LoadCurveKeys (pong/client/client.h) of the files the flags named.
inline p2p::Status LoadCurveKeys(const CurveKeyFiles& files, ClientOptions& options) {
  return LoadCurveKeys(files.server_public_key, files.client_secret_key, options);
}

}  // namespace pong::client
