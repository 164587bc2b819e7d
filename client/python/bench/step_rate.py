#!/usr/bin/env python3
"""Step rate of the Python client against the C++ client, side by side on one server.

Starts a pong-server from the build (or uses --endpoint), then alternates rounds of
pong-step-rate (the C++ client, decoding every frame into a BitFrame) and the same loop in
Python through PongEnv (decoding every frame into a numpy array): random actions, resetting
at episode ends. Prints the median steps/s of each and the ratio Python / C++.

    /usr/bin/python3 client/python/bench/step_rate.py --build build [--steps 20000]
"""

import argparse
import statistics
import time

from side_by_side import add_arguments, bench_server, cpp_rate, load


def python_rate(endpoint, steps, warmup, seed):
    import numpy as np
    import pong_client

    actions = np.random.default_rng(seed).integers(3, size=steps + warmup).tolist()
    with pong_client.PongEnv(endpoint, seed=seed) as env:
        env.reset()
        start = cpu_start = None
        for i, action in enumerate(actions):
            if i == warmup:
                start, cpu_start = time.perf_counter(), time.process_time()
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        seconds = time.perf_counter() - start
        cpu = time.process_time() - cpu_start
        return steps / seconds, 1e6 * cpu / steps


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_arguments(parser)
    parser.add_argument("--steps", type=int, default=20000, help="timed steps per round")
    parser.add_argument("--warmup", type=int, default=500)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()

    with bench_server(args) as endpoint:
        cpp, python = [], []
        for _ in range(args.rounds):
            cpp.append(cpp_rate(args, endpoint, args.steps, args.warmup))
            python.append(python_rate(endpoint, args.steps, args.warmup, args.seed))
    print("endpoint %s, %d steps x %d rounds (median; client CPU = the client process's own "
          "CPU time per step); %s" % (endpoint, args.steps, args.rounds, load()))
    medians = {}
    for name, runs in (("cpp_client", cpp), ("python_client", python)):
        rate = statistics.median(r for r, _ in runs)
        cpu = statistics.median(c for _, c in runs)
        medians[name] = (rate, cpu)
        print("%-13s %8.0f steps/s  %6.1f us client CPU/step   rounds: %s"
              % (name, rate, cpu, " ".join("%.0f" % r for r, _ in runs)))
    ratio = medians["python_client"][0] / medians["cpp_client"][0]
    print("ratio python/cpp %.2f steps/s (goal >= 0.5); client CPU python/cpp %.1fx"
          % (ratio, medians["python_client"][1] / medians["cpp_client"][1]))


if __name__ == "__main__":
    main()
