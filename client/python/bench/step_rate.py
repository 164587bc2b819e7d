#!/usr/bin/env python3
"""Step rate of the Python client against the C++ client, side by side on one server.

Starts a pong-server from the build (or uses --endpoint), then alternates rounds of
pong-step-rate (the C++ client, decoding every frame into a BitFrame) and the same loop in
Python through PongEnv (decoding every frame into a numpy array): random actions, resetting
at episode ends. Prints the median steps/s of each and the ratio Python / C++.

    /usr/bin/python3 client/python/bench/step_rate.py --build build [--steps 20000]
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import time


def python_rate(endpoint, steps, warmup, seed):
    import numpy as np
    import pong_client

    actions = np.random.default_rng(seed).integers(3, size=steps + warmup).tolist()
    with pong_client.PongEnv(endpoint, seed=seed) as env:
        env.reset()
        start = None
        for i, action in enumerate(actions):
            if i == warmup:
                start = time.perf_counter()
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return steps / (time.perf_counter() - start)


def cpp_rate(binary, endpoint, steps, warmup, seed):
    out = subprocess.run([binary, "--server", endpoint, "--steps", str(steps), "--warmup",
                          str(warmup), "--seed", str(seed)], capture_output=True, text=True,
                         check=True, timeout=600).stdout
    return float(re.search(r"steps_per_second=([0-9.]+)", out).group(1))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build", help="the CMake build directory")
    parser.add_argument("--endpoint", help="use this running server instead of starting one")
    parser.add_argument("--steps", type=int, default=20000, help="timed steps per round")
    parser.add_argument("--warmup", type=int, default=500)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    sys.path.insert(0, os.path.join(args.build, "python"))
    from pong_client.server_process import ServerProcess

    step_rate = os.path.join(args.build, "client", "conformance", "pong-step-rate")
    server = None
    endpoint = args.endpoint
    if endpoint is None:
        server = ServerProcess(os.path.join(args.build, "server", "pong-server"),
                               ["--log-level", "warn"])
        endpoint = server.endpoint
    try:
        cpp, python = [], []
        for _ in range(args.rounds):
            cpp.append(cpp_rate(step_rate, endpoint, args.steps, args.warmup, args.seed))
            python.append(python_rate(endpoint, args.steps, args.warmup, args.seed))
    finally:
        if server is not None:
            server.stop()
    cpp_median, python_median = statistics.median(cpp), statistics.median(python)
    print("endpoint %s, %d steps x %d rounds (median)" % (endpoint, args.steps, args.rounds))
    print("cpp_client    %8.0f steps/s   rounds: %s" % (cpp_median,
                                                      " ".join("%.0f" % r for r in cpp)))
    print("python_client %8.0f steps/s   rounds: %s" % (python_median,
                                                      " ".join("%.0f" % r for r in python)))
    print("ratio python/cpp %.2f (goal >= 0.5)" % (python_median / cpp_median))


if __name__ == "__main__":
    main()
