#!/usr/bin/env python3
"""A random agent: plays Pong episodes on a pong-server with uniformly random actions.

    PYTHONPATH=<build>/python python3 client/python/examples/random_agent.py \
        --endpoint tcp://127.0.0.1:5555 --seed 1 --episodes 3
"""

import argparse

import pong_client


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--endpoint", default=pong_client.DEFAULT_ENDPOINT)
    parser.add_argument("--seed", type=int, default=1, help="world and agent seed")
    parser.add_argument("--episodes", type=int, default=3)
    args = parser.parse_args()

    with pong_client.PongEnv(args.endpoint, seed=args.seed) as env:
        print("world %d: actions %s, observations %s" %
              (env.world_id, env.action_space, env.observation_space))
        for _ in range(args.episodes):
            obs, info = env.reset()
            hits, steps, done = 0, 0, False
            while not done:
                obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
                hits += reward > 0
                steps += 1
                done = terminated or truncated
            print("episode %d: %d steps, %d hits, %s" %
                  (info["world_episode"], steps, hits, "terminated" if terminated else "truncated"))


if __name__ == "__main__":
    main()
