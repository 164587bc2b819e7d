"""PongEnv and Client against the real pong-server: episodes, actions, errors, timeouts."""

import os
import re
import subprocess
import sys
import time

import numpy as np
import pytest

import pong_client
from pong.v1 import pong_pb2
from pong_client.server_process import ServerProcess

from conftest import binary, python_encodings

HEIGHT, WIDTH = 200, 300
# Default world: walls (2 rows top and bottom), two 4 x 30 paddles, a 4 x 4 puck.
DEFAULT_ON_PIXELS = 2 * 2 * WIDTH + 2 * 4 * 30 + 4 * 4


def paddle_top(obs, column=10):
    """The top row of the paddle in `column`, below the top wall."""
    rows = np.flatnonzero(obs[2:HEIGHT - 2, column]) + 2
    return int(rows[0])


def test_random_episode_runs_to_its_end(server):
    with pong_client.PongEnv(server.endpoint, seed=1) as env:
        assert env.action_space.n == 3
        assert env.observation_space.shape == (HEIGHT, WIDTH)
        assert env.observation_space.dtype == np.uint8
        assert env.reward_range == (-1.0, 1.0)
        obs, info = env.reset()
        assert env.observation_space.contains(obs)
        assert info["world_episode"] == 1 and info["world_step"] == 0
        assert obs[0:2].all() and obs[HEIGHT - 2:].all(), "walls are on"
        assert int(obs.sum()) == DEFAULT_ON_PIXELS
        rewards = []
        terminated = truncated = False
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert obs.shape == (HEIGHT, WIDTH) and obs.dtype == np.uint8
            assert set(np.unique(obs)) <= {0, 1}
            assert info["world_step"] == len(rewards) + 1
            rewards.append(reward)
        assert set(rewards) <= {-1.0, 0.0, 1.0}
        assert len(rewards) <= env.spec_proto.max_steps == 1000
        if terminated:
            assert rewards[-1] == -1.0 and not truncated
        else:
            assert len(rewards) == 1000
        # The next episode starts cleanly.
        obs, info = env.reset()
        assert info["world_episode"] == 2 and info["world_step"] == 0


def test_action_constants_move_both_paddles(server):
    assert (pong_client.UP, pong_client.DOWN, pong_client.STEADY) == (0, 1, 2)
    with pong_client.PongEnv(server.endpoint, seed=3) as env:
        obs, _ = env.reset()
        start = paddle_top(obs)
        obs, *_ = env.step(pong_client.UP)
        assert paddle_top(obs) == start - 2 == paddle_top(obs, column=286)
        obs, *_ = env.step(pong_client.DOWN)
        obs, *_ = env.step(pong_client.DOWN)
        assert paddle_top(obs) == start + 2
        obs, *_ = env.step(pong_client.STEADY)
        assert paddle_top(obs) == start + 2


def test_same_seed_and_actions_give_the_same_frames(server):
    actions = np.random.default_rng(7).integers(3, size=120)
    runs = []
    for _ in range(2):
        with pong_client.PongEnv(server.endpoint, seed=42) as env:
            obs, _ = env.reset()
            frames, rewards = [obs], []
            for a in actions:
                obs, reward, terminated, truncated, _ = env.step(int(a))
                frames.append(obs)
                rewards.append(reward)
                if terminated or truncated:
                    obs, _ = env.reset()
                    frames.append(obs)
            runs.append((np.stack(frames), rewards))
    assert np.array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    # reset(seed) replays the episode on the same world; another seed plays differently.
    def play(env, seed=None):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(150):
            obs, _, terminated, truncated, _ = env.step(pong_client.STEADY)
            out.append(obs)
            if terminated or truncated:
                break
        return np.stack(out)

    with pong_client.PongEnv(server.endpoint, seed=42) as env:
        fresh = play(env)
    with pong_client.PongEnv(server.endpoint, seed=5) as env:
        reseeded = play(env, seed=42)
        assert np.array_equal(reseeded, fresh)
        assert np.array_equal(play(env, seed=42), fresh)
        assert not np.array_equal(play(env, seed=43), fresh)


def test_every_encoding_gives_the_same_observations(server):
    with pong_client.Client(server.endpoint) as client:
        encodings = python_encodings(client)
    assert pong_pb2.FRAME_ENCODING_PACKED_BITS in encodings
    assert pong_pb2.FRAME_ENCODING_BYTES in encodings
    assert pong_pb2.FRAME_ENCODING_ROW_RUNS in encodings
    assert pong_pb2.FRAME_ENCODING_ROW_DELTA in encodings
    envs = [pong_client.PongEnv(server.endpoint, seed=9, encoding=e) for e in encodings]
    try:
        assert [env.spec_proto.encoding for env in envs] == encodings
        first = [env.reset()[0] for env in envs]
        assert all(np.array_equal(first[0], obs) for obs in first)
        for action in [0, 0, 1, 2, 2, 1] * 5:
            frames = [env.step(action)[0] for env in envs]
            assert all(np.array_equal(frames[0], obs) for obs in frames)
    finally:
        for env in envs:
            env.close()


def test_packed_observations_are_the_pixels_packed_in_every_encoding(server):
    with pong_client.Client(server.endpoint) as client:
        encodings = python_encodings(client)
    actions = np.random.default_rng(8).integers(3, size=80).tolist()
    config = {"max_steps": 30}
    for encoding in encodings:
        with pong_client.PongEnv(server.endpoint, seed=4, config=config,
                                 encoding=encoding) as pixels, \
                pong_client.PongEnv(server.endpoint, seed=4, config=config, encoding=encoding,
                                    obs_type="packed") as packed:
            assert packed.observation_space.shape == (HEIGHT * WIDTH // 8,)
            assert np.max(packed.observation_space.high) == 255
            want, _ = pixels.reset()
            got, _ = packed.reset()
            for action in actions:
                assert got.shape == (HEIGHT * WIDTH // 8,) and got.dtype == np.uint8
                assert packed.observation_space.contains(got)
                assert np.array_equal(got, np.packbits(want))
                assert np.array_equal(np.unpackbits(got).reshape(HEIGHT, WIDTH), want)
                want, reward, terminated, truncated, _ = pixels.step(action)
                got, *outcome, _ = packed.step(action)
                assert outcome == [reward, terminated, truncated]
                if terminated or truncated:
                    want, _ = pixels.reset()
                    got, _ = packed.reset()
    with pytest.raises(ValueError, match="obs_type must be one of 'pixels', 'packed'"):
        pong_client.PongEnv(server.endpoint, obs_type="bits")


def test_runs_observations_are_the_pixels_runs_in_every_encoding(server):
    with pong_client.Client(server.endpoint) as client:
        encodings = python_encodings(client)
    actions = np.random.default_rng(9).integers(3, size=60).tolist()
    config = {"max_steps": 25}
    for encoding in encodings:
        with pong_client.PongEnv(server.endpoint, seed=6, config=config,
                                 encoding=encoding) as pixels, \
                pong_client.PongEnv(server.endpoint, seed=6, config=config, encoding=encoding,
                                    obs_type="runs") as runs:
            want, _ = pixels.reset()
            got, _ = runs.reset()
            for action in actions:
                assert isinstance(got, pong_client.RowRuns) and len(got) == 1
                assert runs.observation_space.contains(got)
                assert got.y.size > 0, "walls, paddles and the puck are lit"
                assert np.array_equal(got.pixels()[0], want)
                want, reward, terminated, truncated, _ = pixels.step(action)
                got, *outcome, _ = runs.step(action)
                assert outcome == [reward, terminated, truncated]
                if terminated or truncated:
                    want, _ = pixels.reset()
                    got, _ = runs.reset()


def test_config_overrides_reach_the_world(server):
    with pong_client.PongEnv(server.endpoint, seed=2, config={"max_steps": 25}) as env:
        assert env.spec_proto.max_steps == 25
        env.reset()
        truncated = False
        for step in range(1, 26):
            _, _, terminated, truncated, info = env.step(pong_client.STEADY)
            assert not terminated
            assert truncated == (step == 25)
        assert truncated


def test_server_errors_are_clear_exceptions(server):
    with pong_client.PongEnv(server.endpoint, seed=1, config={"max_steps": 3}) as env:
        with pytest.raises(pong_client.PongError) as error:
            env.step(pong_client.UP)  # before the first reset
        assert error.value.code == pong_pb2.ERROR_CODE_FAILED_PRECONDITION
        assert error.value.code_name == "ERROR_CODE_FAILED_PRECONDITION"
        assert error.value.server_message
        assert "FAILED_PRECONDITION" in str(error.value) and server.endpoint in str(error.value)
        env.reset()
        for _ in range(3):
            env.step(pong_client.STEADY)
        with pytest.raises(pong_client.PongError) as error:
            env.step(pong_client.STEADY)  # after truncation
        assert error.value.code == pong_pb2.ERROR_CODE_FAILED_PRECONDITION
        # A local mistake is a ValueError before anything is sent.
        for bad in (3, -1, 1.0, "UP", True):
            with pytest.raises(ValueError):
                env.step(bad)
        # The connection is still good after the errors.
        env.reset()
        env.step(np.int64(pong_client.DOWN))
        client = env.client
        with pytest.raises(pong_client.PongError) as error:
            client.step(env.world_id + 1000, pong_pb2.ACTION_UP)
        assert error.value.code == pong_pb2.ERROR_CODE_NOT_FOUND
        with pytest.raises(pong_client.PongError) as error:
            client.step(env.world_id, pong_pb2.ACTION_UNSPECIFIED)
        assert error.value.code == pong_pb2.ERROR_CODE_INVALID_ARGUMENT
        with pytest.raises(pong_client.PongError) as error:
            client.get_ground_truth(env.world_id)  # server started without --ground-truth
        assert error.value.code == pong_pb2.ERROR_CODE_PERMISSION_DENIED
    with pytest.raises(pong_client.PongError) as error:
        pong_client.PongEnv(server.endpoint, config={"paddle_height": 500})
    assert error.value.code == pong_pb2.ERROR_CODE_INVALID_ARGUMENT
    with pytest.raises(pong_client.PongError, match="unknown WorldConfig field 'paddle_size'"):
        pong_client.PongEnv(server.endpoint, config={"paddle_size": 5})


def test_dead_endpoint_times_out_instead_of_hanging(dead_endpoint):
    start = time.monotonic()
    with pytest.raises(pong_client.PongTimeout) as error:
        pong_client.PongEnv(dead_endpoint, timeout_ms=300)
    elapsed = time.monotonic() - start
    assert 0.25 < elapsed < 3.0
    assert isinstance(error.value, TimeoutError)
    assert "server unavailable at %s" % dead_endpoint in str(error.value)


def test_server_dying_mid_episode_gives_a_timeout():
    with ServerProcess(binary("PONG_SERVER")) as process:
        env = pong_client.PongEnv(process.endpoint, seed=1, timeout_ms=400)
        env.reset()
        env.step(pong_client.UP)
        process.stop()
        start = time.monotonic()
        with pytest.raises(pong_client.PongTimeout):
            env.step(pong_client.UP)
        assert time.monotonic() - start < 3.0
        env.close()  # a server that is gone is not an error when closing


def test_close_and_context_manager_close_the_world(server):
    with pong_client.Client(server.endpoint) as client:
        assert client.server_info.protocol_version == pong_pb2.PROTOCOL_VERSION_1
        with pong_client.PongEnv(client=client, seed=1) as env:
            world_id = env.world_id
            assert world_id in [w.world_id for w in client.list_worlds().worlds]
        assert world_id not in [w.world_id for w in client.list_worlds().worlds]
        assert not client.closed  # a borrowed client stays open
        with pytest.raises(pong_client.PongError):
            env.reset()
        env.close()  # idempotent


def test_stream_carries_the_stepped_frames(server):
    with pong_client.PongEnv(server.endpoint, seed=4) as env, \
            pong_client.StreamSubscriber(server.stream_endpoint, env.world_id) as stream:
        env.reset()
        # Subscriptions start asynchronously: step until the stream delivers, then compare.
        deadline = time.monotonic() + 5
        while stream.next(50) is None:
            assert time.monotonic() < deadline, "no streamed frame within 5 s"
            _, _, terminated, truncated, _ = env.step(pong_client.STEADY)
            if terminated or truncated:
                env.reset()
        while stream.next(50) is not None:
            pass
        obs, reward, _, _, info = env.step(pong_client.DOWN)
        message = stream.next(2000)
        assert message is not None
        topic, frame = message
        assert topic == "world/%d/" % env.world_id == env.spec_proto.stream_topic
        assert frame.action == pong_pb2.ACTION_DOWN
        assert frame.observation.step == info["world_step"]
        assert np.array_equal(pong_client.decode_frame(frame.observation.frame), obs)


def test_pipelined_requests_are_answered_in_order(server):
    with pong_client.Client(server.endpoint) as client:
        world = client.create_world(seed=8).world_id
        client.reset(world)
        requests = []
        for action in (pong_pb2.ACTION_UP, pong_pb2.ACTION_DOWN, pong_pb2.ACTION_STEADY):
            request = pong_pb2.Request()
            request.step.world_id = world
            request.step.action = action
            requests.append(client.send(request))
        replies = [client.receive() for _ in requests]
        assert [r.request_id for r in replies] == requests
        assert [r.observation.step for r in replies] == [1, 2, 3]


def test_random_agent_example_plays_episodes(server):
    example = os.path.join(os.path.dirname(__file__), "..", "..", "client", "python",
                           "examples", "random_agent.py")
    result = subprocess.run([sys.executable, example, "--endpoint", server.endpoint,
                             "--seed", "3", "--episodes", "2"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith("world ") and "Discrete(3)" in lines[0]
    assert [re.match(r"episode (\d+): \d+ steps, \d+ hits, (terminated|truncated)", line)
            is not None for line in lines[1:]] == [True, True]


def test_render_rgb_array_is_the_latest_frame_in_rgb(server):
    with pong_client.PongEnv(server.endpoint, seed=6, render_mode="rgb_array",
                             obs_type="packed") as env:
        assert env.render() is None, "nothing to render before the first reset"
        env.reset()
        obs, *_ = env.step(pong_client.UP)
        image = env.render()
        assert image.shape == (200, 300, 3) and image.dtype == np.uint8
        pixels = np.unpackbits(obs)[:200 * 300].reshape(200, 300)
        for channel in range(3):
            assert np.array_equal(image[:, :, channel], pixels * 255)
    with pong_client.PongEnv(server.endpoint, seed=6) as env:
        env.reset()
        assert env.render() is None, "no render_mode: render() returns None"
    with pytest.raises(ValueError, match="render_mode"):
        pong_client.PongEnv(server.endpoint, render_mode="human")


def test_pong_env_has_gymnasiums_env_api_on_the_path_without_gymnasium(server):
    """What Gymnasium's check_env asks of an environment, asked here of the class as it is
    when Gymnasium is not importable (then its spaces are pong_client.spaces')."""
    import inspect

    try:
        import gymnasium
    except ImportError:
        gymnasium = None
    with pong_client.PongEnv(server.endpoint, seed=8, render_mode="rgb_array") as env:
        if gymnasium is not None:
            assert isinstance(env, gymnasium.Env)
        assert env.metadata["render_modes"] == ["rgb_array"] and env.metadata["render_fps"] > 0
        assert env.render_mode == "rgb_array" and env.unwrapped is env
        parameters = inspect.signature(env.reset).parameters
        assert {"seed", "options"} <= set(parameters)
        assert env.action_space.n == 3 and env.action_space.dtype == np.int64
        assert env.observation_space.shape == (HEIGHT, WIDTH)
        assert env.observation_space.dtype == np.uint8
        # reset(seed) is deterministic, reset(options={}) accepted, observations in the space.
        first, info = env.reset(seed=123)
        assert env.observation_space.contains(first) and isinstance(info, dict)
        env.reset(options={})
        again, _ = env.reset(seed=123)
        assert np.array_equal(first, again)
        # The same seed, the same sampled actions and the same steps.
        runs = []
        for _ in range(2):
            env.reset(seed=5)
            env.action_space.seed(5)
            runs.append([env.step(env.action_space.sample()) for _ in range(20)])
        for (obs_a, *rest_a, info_a), (obs_b, *rest_b, info_b) in zip(*runs):
            assert np.array_equal(obs_a, obs_b) and rest_a == rest_b
            # The infos too: "world_episode" counts from the seeded reset.
            assert info_a == info_b and info_a["world_episode"] == 1
        assert env.episode > 1  # the world's own count
        obs, reward, terminated, truncated, info = runs[0][-1]
        assert env.observation_space.contains(obs)
        assert isinstance(reward, float) and isinstance(terminated, bool)
        assert isinstance(truncated, bool) and isinstance(info, dict)
        assert env.render().shape == (HEIGHT, WIDTH, 3)
        env.close()
        env.close()  # closing twice is no error


def test_gymnasium_check_env_and_wrappers_accept_pong_env(server, tmp_path):
    gymnasium = pytest.importorskip(
        "gymnasium", reason="Gymnasium is not importable here (Debian does not package it): "
        "check_env and its wrappers were not run")
    from gymnasium.utils.env_checker import check_env
    from gymnasium.wrappers import (FrameStackObservation, RecordEpisodeStatistics,
                                    RecordVideo)

    with pong_client.PongEnv(server.endpoint, seed=3, render_mode="rgb_array",
                             config={"max_steps": 60}) as env:
        assert isinstance(env, gymnasium.Env)
        assert isinstance(env.action_space, gymnasium.spaces.Discrete)
        assert isinstance(env.observation_space, gymnasium.spaces.Box)
        check_env(env, skip_close_check=True)
    with pong_client.PongEnv(server.endpoint, seed=3, config={"max_steps": 60}) as env:
        stats = RecordEpisodeStatistics(FrameStackObservation(env, 4))
        obs, _ = stats.reset(seed=3)
        assert obs.shape == (4, HEIGHT, WIDTH)
        done = False
        while not done:
            _, _, terminated, truncated, info = stats.step(pong_client.STEADY)
            done = terminated or truncated
        assert "episode" in info


def test_gymnasium_record_video_takes_pong_envs_frames(server, tmp_path):
    """RecordVideo records an episode where moviepy (its encoder) is importable; where it is
    not, RecordVideo refuses to start, and the frames it would take are checked instead:
    Gymnasium's RenderCollection gathers render() after reset and each step, as RecordVideo's
    capture does, and each is the observation as an RGB image."""
    gymnasium = pytest.importorskip(
        "gymnasium", reason="Gymnasium is not importable here (Debian does not package it): "
        "RecordVideo was not run")
    from gymnasium.wrappers import RecordVideo, RenderCollection

    try:
        import moviepy  # noqa: F401
    except ImportError:
        moviepy = None
    with pong_client.PongEnv(server.endpoint, seed=3, render_mode="rgb_array",
                             config={"max_steps": 60}) as env:
        if moviepy is not None:
            video = RecordVideo(env, str(tmp_path / "video"), episode_trigger=lambda e: e == 0)
            video.reset(seed=3)
            done = False
            while not done:
                _, _, terminated, truncated, _ = video.step(pong_client.UP)
                done = terminated or truncated
            video.close()
            assert list((tmp_path / "video").glob("*.mp4")), "RecordVideo wrote the episode"
            return
        with pytest.raises(gymnasium.error.DependencyNotInstalled, match="(?i)moviepy"):
            RecordVideo(env, str(tmp_path / "video"))
        frames = RenderCollection(env)
        assert frames.render_mode == "rgb_array_list"
        obs, _ = frames.reset(seed=3)
        observations, done = [obs], False
        while not done:
            obs, _, terminated, truncated, _ = frames.step(pong_client.UP)
            observations.append(obs)
            done = terminated or truncated
        rendered = frames.render()
        assert len(rendered) == len(observations) <= 61
        for image, obs in zip(rendered, observations):
            assert isinstance(image, np.ndarray) and image.dtype == np.uint8
            assert image.shape == (HEIGHT, WIDTH, 3)
            for channel in range(3):
                assert np.array_equal(image[:, :, channel], obs * 255)
        assert env.metadata["render_fps"] > 0  # RecordVideo's frame rate
    pytest.skip("moviepy (RecordVideo's encoder) is not importable: its %d frames were checked, "
                "no video written" % len(rendered))
