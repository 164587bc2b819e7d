"""The Python client and the C++ client (via pong-replay) see byte-identical frames, rewards
and episode ends for the same seed and actions."""

import subprocess

import numpy as np
import pytest

import pong_client
from pong.v1 import pong_pb2

from conftest import binary


def cpp_run(endpoint, seed, actions, extra=()):
    """pong-replay's observations: (episode, step, reward, terminated, truncated, bytes)."""
    result = subprocess.run(
        [binary("PONG_REPLAY"), "--server", endpoint, "--seed", str(seed), "--actions",
         ",".join(str(a) for a in actions), *extra],
        capture_output=True, text=True, timeout=120, check=True)
    rows = []
    for line in result.stdout.splitlines():
        episode, step, reward, terminated, truncated, frame = line.split()
        rows.append((int(episode), int(step), float(reward), terminated == "1",
                     truncated == "1", bytes.fromhex(frame)))
    return rows


def python_run(endpoint, seed, actions, encoding, obs_type="pixels", config=None):
    """The same loop as pong-replay through PongEnv: reset, then step, resetting at ends."""
    def packed(obs):
        return (obs.packed()[0] if obs_type == "runs" else np.packbits(obs)).tobytes()

    rows = []
    with pong_client.PongEnv(endpoint, seed=seed, encoding=encoding, config=config,
                             obs_type=obs_type) as env:
        obs, info = env.reset()
        rows.append((info["world_episode"], info["world_step"], 0.0, False, False, packed(obs)))
        over = False
        for action in actions:
            if over:
                obs, info = env.reset()
                rows.append((info["world_episode"], info["world_step"], 0.0, False, False, packed(obs)))
            obs, reward, terminated, truncated, info = env.step(int(action))
            rows.append((info["world_episode"], info["world_step"], reward, terminated, truncated,
                         packed(obs)))
            over = terminated or truncated
    return rows


@pytest.mark.parametrize("encoding, obs_type", [
    (pong_pb2.FRAME_ENCODING_PACKED_BITS, "pixels"), (pong_pb2.FRAME_ENCODING_BYTES, "pixels"),
    (pong_pb2.FRAME_ENCODING_ROW_RUNS, "pixels"), (pong_pb2.FRAME_ENCODING_ROW_RUNS, "runs")])
def test_python_and_cpp_clients_see_identical_runs(server, encoding, obs_type):
    seed = 20260
    actions = np.random.default_rng(11).integers(3, size=600)
    cpp = cpp_run(server.endpoint, seed, actions)
    python = python_run(server.endpoint, seed, actions, encoding, obs_type)
    assert len(cpp) == len(python) > len(actions)
    assert sum(1 for row in cpp if row[1] == 0) >= 2, "the script spans several episodes"
    assert any(row[2] != 0 for row in cpp), "the script includes a hit or a miss"
    for index, (c, p) in enumerate(zip(cpp, python)):
        assert c[:5] == p[:5], "observation %d: C++ %s, Python %s" % (index, c[:5], p[:5])
        assert c[5] == p[5], "observation %d: frames differ" % index


def test_raw_wire_bytes_match_the_cpp_client(server):
    """The packed bytes on the wire, as the low-level Client returns them, are the bytes the
    C++ client decoded; truncation at a small cap agrees too."""
    seed, actions = 5, [2] * 45
    cpp = cpp_run(server.endpoint, seed, actions, ["--max-steps", "20"])
    with pong_client.Client(server.endpoint) as client:
        world = client.create_world({"max_steps": 20}, seed=seed).world_id
        observations = [client.reset(world)]
        for action in actions:
            if observations[-1].terminated or observations[-1].truncated:
                observations.append(client.reset(world))
            observations.append(client.step(world, action + 1))
    assert [row[5] for row in cpp] == [o.frame.data for o in observations]
    assert [row[4] for row in cpp] == [o.truncated for o in observations]
    assert sum(row[4] for row in cpp) == 2
