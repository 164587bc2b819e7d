#pragma once

// The project's rows: the C++ client's Step against a pong-server, issued as the row's shape
// says. kLockStep uses Client::Step (and Client::Reset at episode ends), kBatch
// Client::RunBatch over k worlds (a world whose episode ended is reset by its next item),
// kPipelined k raw Step requests in flight through a RequestChannel, one world each. Every
// frame is decoded into an Observation, as the agent's are. Actions are random, seeded.

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>

#include "bench/bench_row.h"
#include "bench/round_trip_log.h"
#include "pong/client/context.h"
#include "pong/common/status.h"

namespace pong::bench {

// Where and how a project row connects: a request endpoint and, for inproc://, the Context the
// server bound it in; the server's public key and the client's secret key over CURVE (both
// empty: plain); the client's busy-poll (client::ClientOptions::busy_poll_us); the server's
// process id when it is a process of its own (0: it runs in this one), whose CPU is measured.
struct StepTarget {
  std::string endpoint;
  std::optional<client::Context> context;
  std::string server_public_key{};
  std::string client_secret_key{};
  int busy_poll_us = 0;
  pid_t server_pid = 0;
};

// Runs the project row of `shape` against `target` on worlds of its own (created, reset, and
// closed afterwards). A failed call fails the row with its Status.
p2p::Result<RowFigures> RunStepRow(const StepTarget& target, const RowShape& shape,
                                   const RowTiming& timing, uint64_t seed);

// The mean request and reply sizes of `shape`'s round trips (Step requests and Observation
// replies, or Batch requests of k items and their replies) over a short seeded run against
// `target`: the payloads the bare row of the shape sends.
p2p::Result<PayloadSizes> MeasurePayloadSizes(const StepTarget& target, const RowShape& shape,
                                              uint64_t seed);

}  // namespace pong::bench
