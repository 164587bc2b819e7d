#!/usr/bin/env python3
"""World-steps/s of PongVectorEnv against the C++ client at the same K, on one server.

Starts a pong-server from the build (or uses --endpoint), then, for each K, alternates rounds
(each round every frame encoding in turn) of the C++ client (pong-step-rate --batch K: K
worlds, one RunBatch per step, every frame decoded into a BitFrame) and of the same loop
through PongVectorEnv with each observation type ("pixels", the default (K, 200, 300) 0/1
array; "packed", the (K, 7500) PACKED_BITS bytes; "packed" with copy=False, one reused array;
"runs", the frames' row runs as flat arrays): random actions, episodes restarted at their ends (the C++ loop by
its next batch, PongVectorEnv by its autoreset). Prints the median world-steps/s of each, the
ratios Python / C++, the Python process's CPU time per world-step and the bytes of Batch
replies per world-step.

    /usr/bin/python3 client/python/bench/vector_rate.py --build build [--k 1,16,64]
        [--encoding packed,row_runs,row_delta]
"""

import argparse
import statistics
import time

from side_by_side import add_arguments, bench_server, cpp_rate, load

# (column, obs_type, copy) of each PongVectorEnv variant measured.
VARIANTS = (("pixels", "pixels", True), ("packed", "packed", True),
            ("no-copy", "packed", False), ("runs", "runs", True))


def reply_bytes(endpoint, k, steps, seed, encoding):
    """Bytes of the Batch replies (the whole Response messages) per world-step of a short
    untimed PongVectorEnv run."""
    import numpy as np
    import pong_client

    with pong_client.PongVectorEnv(k, endpoint, seed=seed, encoding=encoding) as envs:
        envs.reset()
        client = envs.client
        exchange = client._exchange
        total = [0]

        def counted(*args):
            replies = exchange(*args)
            total[0] += sum(len(reply) for _, reply in replies)
            return replies
        client._exchange = counted
        for action in np.random.default_rng(seed).integers(3, size=(steps, k)):
            envs.step(action)
        return total[0] / (steps * k)


def python_rate(endpoint, k, world_steps, warmup, seed, encoding, obs_type, copy):
    import numpy as np
    import pong_client

    steps = max(1, world_steps // k)
    actions = np.random.default_rng(seed).integers(3, size=(steps + warmup, k))
    with pong_client.PongVectorEnv(k, endpoint, seed=seed, encoding=encoding,
                                   obs_type=obs_type, copy=copy) as envs:
        envs.reset()
        for action in actions[:warmup]:
            envs.step(action)
        start, cpu_start = time.perf_counter(), time.process_time()
        for action in actions[warmup:]:
            envs.step(action)
        seconds = time.perf_counter() - start
        cpu = time.process_time() - cpu_start
        return steps * k / seconds, 1e6 * cpu / (steps * k)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    parser.add_argument("--k", default="1,16,64", help="worlds per step, comma-separated")
    parser.add_argument("--encoding", default="packed,row_runs,row_delta",
                        help="frame encodings, comma-separated: packed, row_runs, row_delta")
    parser.add_argument("--world-steps", type=int, default=20000,
                        help="timed world-steps per round")
    parser.add_argument("--warmup", type=int, default=20, help="untimed steps first")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()

    wire = {"packed": 1, "row_runs": 3, "row_delta": 4}  # pong.v1.FrameEncoding values
    ks = [int(k) for k in args.k.split(",")]
    encodings = args.encoding.split(",")
    for encoding in encodings:
        if encoding not in wire:
            parser.error("unknown encoding %r (choose from %s)" % (encoding, ", ".join(wire)))
    rows = []
    with bench_server(args) as endpoint:
        for k in ks:
            # Each round measures every encoding in turn, so that a change of the machine's
            # load falls on all of them.
            cpp = {encoding: [] for encoding in encodings}
            python = {encoding: {name: [] for name, _, _ in VARIANTS} for encoding in encodings}
            for _ in range(args.rounds):
                for encoding in encodings:
                    cpp[encoding].append(cpp_rate(args, endpoint, args.world_steps,
                                                  args.warmup * k, batch=k,
                                                  encoding=wire[encoding]))
                    for name, obs_type, copy in VARIANTS:
                        python[encoding][name].append(python_rate(
                            endpoint, k, args.world_steps, args.warmup, args.seed,
                            wire[encoding], obs_type, copy))
            for encoding in encodings:
                rows.append((encoding, k, cpp[encoding], python[encoding],
                             reply_bytes(endpoint, k, max(1, 2000 // k), args.seed,
                                         wire[encoding])))
    from pong_client import _native
    print("endpoint %s, %d world-steps x %d rounds (median), C++: pong-step-rate --batch K; %s"
          % (endpoint, args.world_steps, args.rounds, load()))
    print("ROW_RUNS decoder: %s" % ("compiled (%s)" % _native.PATH if _native.library else
                                    "numpy (%s)" % _native.reason))
    print("world-steps/s (ratio to C++) | Python CPU us per world-step | reply bytes per "
          "world-step")
    print("%-9s %4s %9s " % ("encoding", "K", "C++") + " ".join(
        "%15s" % name for name, _, _ in VARIANTS) + " | " + " ".join(
        "%7s" % name for name, _, _ in VARIANTS) + " | %7s" % "bytes")
    for encoding, k, cpp, python, size in rows:
        cpp_median = statistics.median(r for r, _ in cpp)
        rates = [statistics.median(r for r, _ in python[name]) for name, _, _ in VARIANTS]
        cpus = [statistics.median(c for _, c in python[name]) for name, _, _ in VARIANTS]
        print("%-9s %4d %9.0f " % (encoding, k, cpp_median) + " ".join(
            "%8.0f (%.2f)" % (rate, rate / cpp_median) for rate in rates) + " | "
            + " ".join("%7.1f" % cpu for cpu in cpus) + " | %7.0f" % size)


if __name__ == "__main__":
    main()
