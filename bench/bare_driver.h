#pragma once

// The bare rows: round trips of a shape's payload sizes to an EchoServer over a plain ZeroMQ
// DEALER, issued the way the project's row of that shape issues them (one at a time, or
// `k` in flight for kPipelined).

#include <sys/types.h>

#include <string>

#include <zmq.hpp>

#include "bench/bench_row.h"
#include "bench/round_trip_log.h"
#include "pong/common/status.h"

namespace pong::bench {

// Runs the bare row of `shape` against the echo server at `endpoint` with payloads `sizes`.
// The DEALER lives in `shared` when given (inproc needs the server's context), else in a
// context of its own, as a Client without a Context has. With `busy_poll_us` > 0 each receive
// first spins on non-blocking receives for up to that many microseconds, then blocks: the most
// a client's busy-poll can gain over each transport. `server_pid` > 0: the echo is that
// process, whose CPU is measured (0: it runs in this one). kUnavailable when a reply does not
// come within 5 s.
p2p::Result<RowFigures> RunBareRow(zmq::context_t* shared, const std::string& endpoint,
                                   const RowShape& shape, const PayloadSizes& sizes,
                                   const RowTiming& timing, int busy_poll_us, pid_t server_pid);

}  // namespace pong::bench
