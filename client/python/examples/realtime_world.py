#!/usr/bin/env python3
"""Creates a real-time world (the server's clock advances it) and steers it with random
actions, so that a spectator has something to watch:

    PYTHONPATH=<build>/python python3 client/python/examples/realtime_world.py --seconds 30 &
    <build>/client/view/pong-view --ascii          # or --record run.avi

In a real-time world the latest action wins, episodes restart by themselves and every frame
is streamed (topic "world/<id>/"). Ctrl-C (SIGINT) stops it early, closing the world.
"""

import argparse
import time

import numpy as np

import pong_client


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--endpoint", default=pong_client.DEFAULT_ENDPOINT)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--tick-rate", type=float, default=30.0, help="steps per second")
    parser.add_argument("--seconds", type=float, default=30.0, help="how long to keep it")
    parser.add_argument("--action-period", type=float, default=0.2,
                        help="seconds between random action changes")
    args = parser.parse_args()

    rng = np.random.default_rng(args.seed)
    with pong_client.Client(args.endpoint, client_name="realtime_world.py") as client:
        spec = client.create_world(seed=args.seed, tick_rate_hz=args.tick_rate)
        print("real-time world %d at %.0f Hz, stream topic %s"
              % (spec.world_id, spec.tick_rate_hz, spec.stream_topic), flush=True)
        try:
            client.reset(spec.world_id)
            end = time.monotonic() + args.seconds
            while time.monotonic() < end:
                action = pong_client.WIRE_ACTIONS[int(rng.integers(3))]
                observation = client.step(spec.world_id, action)
                print("\repisode %d step %d" % (observation.episode, observation.step),
                      end="", flush=True)
                time.sleep(args.action_period)
        except KeyboardInterrupt:
            pass
        finally:
            print()
            client.close_world(spec.world_id)


if __name__ == "__main__":
    main()
