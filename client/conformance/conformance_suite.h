#pragma once

// The pong.v1 conformance suite: the protocol's behaviours (proto/pong/v1/pong.proto,
// docs/protocol.md and docs/world.md) checked against any server at an endpoint, so that an
// alternate server implementation can show it speaks the protocol. It talks raw ZeroMQ + protobuf
// (WireConnection), never through the project's client library.
//
// Checks run in a fixed order; each creates and closes its own worlds. A check that needs a
// capability the server does not offer (e.g. "ground_truth", "realtime", the BYTES encoding,
// a stream endpoint) checks the documented refusal instead, or is skipped.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "client/conformance/wire_connection.h"

namespace pong::conformance {

struct ConformanceOptions {
  std::string endpoint = "tcp://127.0.0.1:5555";  // the server's request socket
  std::optional<std::string> stream_endpoint;     // its PUB stream; unset = skip stream checks
  int timeout_ms = 3000;                          // per reply (and per awaited stream frame)
  // The server's limit on open worlds, when known (e.g. pong-server --max-worlds N): the suite
  // then checks that one world more is refused with RESOURCE_EXHAUSTED. Unset = skip.
  std::optional<int> max_worlds;
  // Runs only the checks whose name starts with one of these, after handshake.version_1 (the
  // handshake the other checks rely on), which always runs: {"handshake.version_1"} is a
  // health probe that opens no world. Empty = every check.
  std::vector<std::string> only;
  // CURVE keys for every connection and subscription of the suite; empty = plain.
  CurveClientKeys curve;
};

// The outcome of one check.
struct CheckResult {
  std::string name;  // e.g. "step.bad_action"
  bool passed = false;
  bool skipped = false;  // not applicable to this server; neither passed nor failed
  std::string detail;    // why it failed or was skipped; empty when it passed
};

// Runs every selected check against the server in `options`, calling `report` after each (for live
// output), and returns all results. Never throws: transport errors fail the check at hand.
std::vector<CheckResult> RunConformance(const ConformanceOptions& options,
                                        const std::function<void(const CheckResult&)>& report);

}  // namespace pong::conformance
