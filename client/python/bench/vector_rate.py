#!/usr/bin/env python3
"""World-steps/s of PongVectorEnv against the C++ client at the same K, on one server.

Starts a pong-server from the build (or uses --endpoint), then, for each K and frame encoding,
alternates rounds of the C++ client and of the same loop in Python: K worlds stepped with
random actions, every frame decoded (the C++ client into BitFrames, PongVectorEnv into one
(K, 200, 300) numpy array), episodes restarted at their ends. Prints the median world-steps/s
of each, the Python client's own CPU time per world-step and the ratio Python / C++.

The C++ side is server_bench's BM_RunBatchTcpLoopback/K (Client::RunBatch over TCP loopback
against a server thread of its own, the same loop: K worlds, episode ends reset by the next
batch) when the build has it, else pong-step-rate's lock-step loop (one world, one request per
step), which the table then names as the only C++ figure there is.

    /usr/bin/python3 client/python/bench/vector_rate.py --build build [--k 1,16,64]
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ENCODINGS = ("packed", "row_runs")


def python_rate(endpoint, k, world_steps, warmup, seed, encoding):
    import numpy as np
    import pong_client

    steps = max(1, world_steps // k)
    actions = np.random.default_rng(seed).integers(3, size=(steps + warmup, k))
    with pong_client.PongVectorEnv(k, endpoint, seed=seed, encoding=encoding) as envs:
        envs.reset()
        for action in actions[:warmup]:
            envs.step(action)
        start, cpu_start = time.perf_counter(), time.process_time()
        for action in actions[warmup:]:
            envs.step(action)
        seconds = time.perf_counter() - start
        cpu = time.process_time() - cpu_start
        return steps * k / seconds, 1e6 * cpu / (steps * k)


def cpp_batch_rate(binary, k, encoding, seconds):
    """world-steps/s of server_bench's BM_RunBatchTcpLoopback at K worlds per batch."""
    name = "BM_RunBatchTcpLoopback/K:%d/encoding:%d/real_time" % (k, encoding)
    with tempfile.NamedTemporaryFile(suffix=".json") as out:
        # The JSON goes to a file: the benchmark's server thread logs to stdout.
        subprocess.run([binary, "--benchmark_filter=^%s$" % name,
                        "--benchmark_min_time=%g" % seconds, "--benchmark_out=" + out.name,
                        "--benchmark_out_format=json"], capture_output=True, check=True,
                       timeout=600)
        benchmarks = json.load(out)["benchmarks"]
    if not benchmarks:
        raise RuntimeError("%s has no benchmark %s" % (binary, name))
    return benchmarks[0]["world_steps_per_s"], None


def cpp_lockstep_rate(binary, endpoint, world_steps, warmup, seed):
    out = subprocess.run([binary, "--server", endpoint, "--steps", str(world_steps), "--warmup",
                          str(warmup), "--seed", str(seed)], capture_output=True, text=True,
                         check=True, timeout=600).stdout
    match = re.search(r"steps_per_second=([0-9.]+) cpu_us_per_step=([0-9.]+)", out)
    return float(match.group(1)), float(match.group(2))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build", help="the CMake build directory")
    parser.add_argument("--endpoint", help="use this running server instead of starting one")
    parser.add_argument("--k", default="1,16,64", help="worlds per step, comma-separated")
    parser.add_argument("--encoding", default="packed,row_runs",
                        help="frame encodings, comma-separated: packed, row_runs")
    parser.add_argument("--world-steps", type=int, default=20000,
                        help="timed world-steps per round")
    parser.add_argument("--warmup", type=int, default=50, help="untimed steps first")
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--cpp-seconds", type=float, default=1.0,
                        help="least time of each C++ batch round (benchmark_min_time)")
    args = parser.parse_args()

    sys.path.insert(0, os.path.join(args.build, "python"))
    from pong.v1 import pong_pb2
    from pong_client.server_process import ServerProcess

    wire = {"packed": pong_pb2.FRAME_ENCODING_PACKED_BITS,
            "row_runs": pong_pb2.FRAME_ENCODING_ROW_RUNS}
    ks = [int(k) for k in args.k.split(",")]
    encodings = args.encoding.split(",")
    for encoding in encodings:
        if encoding not in wire:
            parser.error("unknown encoding %r (choose from %s)" % (encoding, ", ".join(wire)))
    step_rate = os.path.join(args.build, "client", "conformance", "pong-step-rate")
    server_bench = os.path.join(args.build, "tests", "server", "server_bench")
    batches = os.access(server_bench, os.X_OK)
    server = None
    endpoint = args.endpoint
    if endpoint is None:
        server = ServerProcess(os.path.join(args.build, "server", "pong-server"),
                               ["--log-level", "warn"])
        endpoint = server.endpoint
    try:
        import pong_client
        with pong_client.Client(endpoint) as client:
            served = set(client.server_info.encodings)
            native = client.max_batch_items
        rows = []
        for encoding in encodings:
            if wire[encoding] not in served:
                print("skipping %s: the server does not send it" % encoding)
                continue
            for k in ks:
                cpp, python = [], []
                for _ in range(args.rounds):
                    cpp.append(cpp_batch_rate(server_bench, k, wire[encoding], args.cpp_seconds)
                               if batches else
                               cpp_lockstep_rate(step_rate, endpoint, args.world_steps,
                                                 args.warmup, args.seed))
                    python.append(python_rate(endpoint, k, args.world_steps, args.warmup,
                                              args.seed, wire[encoding]))
                rows.append((encoding, k, cpp, python))
    finally:
        if server is not None:
            server.stop()
    print("endpoint %s, %d world-steps x %d rounds (median), server batches: %s; C++ side: %s"
          % (endpoint, args.world_steps, args.rounds,
             "up to %d items" % native if native else "no (one request per world)",
             "server_bench BM_RunBatchTcpLoopback (its own server thread)" if batches
             else "pong-step-rate lock-step (K = 1 only: this build has no C++ batch bench)"))
    print("%-9s %4s %13s %13s %14s %7s" % ("encoding", "K", "cpp w-st/s", "python w-st/s",
                                             "py CPU us/w-st", "py/cpp"))
    for encoding, k, cpp, python in rows:
        cpp_median = statistics.median(r for r, _ in cpp)
        python_median = statistics.median(r for r, _ in python)
        print("%-9s %4d %13.0f %13.0f %14.1f %7.2f" % (
            encoding, k, cpp_median, python_median, statistics.median(c for _, c in python),
            python_median / cpp_median))


if __name__ == "__main__":
    main()
