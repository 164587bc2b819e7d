"""What the Python client benchmarks share: the server they measure on and the C++ client they
are measured against.

bench_server(args) yields the endpoint of the server: --endpoint when given, else a
pong-server of the build started on free loopback ports (pong_client.server_process), stopped
afterwards. cpp_rate runs pong-step-rate (the C++ client) against that same server.
"""

import contextlib
import os
import re
import subprocess
import sys


def add_arguments(parser):
    """The options every benchmark takes: --build, --endpoint, --seed."""
    parser.add_argument("--build", default="build", help="the CMake build directory")
    parser.add_argument("--endpoint", help="use this running server instead of starting one")
    parser.add_argument("--seed", type=int, default=1)


@contextlib.contextmanager
def bench_server(args):
    """The request endpoint to measure on; makes <build>/python importable."""
    sys.path.insert(0, os.path.join(args.build, "python"))
    if args.endpoint is not None:
        yield args.endpoint
        return
    from pong_client.server_process import ServerProcess
    with ServerProcess(os.path.join(args.build, "server", "pong-server"),
                       ["--log-level", "warn"]) as server:
        yield server.endpoint


def cpp_rate(args, endpoint, world_steps, warmup, batch=0, encoding=1):
    """(world-steps/s, client CPU us per world-step) of pong-step-rate against `endpoint`:
    lock-step on one world (batch 0), or `batch` worlds stepped by one RunBatch each step."""
    binary = os.path.join(args.build, "bench", "pong-step-rate")
    out = subprocess.run([binary, "--server", endpoint, "--steps", str(world_steps),
                          "--warmup", str(warmup), "--seed", str(args.seed), "--batch",
                          str(batch), "--encoding", str(encoding)],
                         capture_output=True, text=True, check=True, timeout=600).stdout
    match = re.search(r"steps_per_second=([0-9.]+) cpu_us_per_step=([0-9.]+)", out)
    return float(match.group(1)), float(match.group(2))


def load():
    """The machine's load averages (1, 5, 15 minutes), for the report."""
    return "load average %.2f, %.2f, %.2f" % os.getloadavg()
