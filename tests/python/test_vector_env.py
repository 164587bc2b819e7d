"""Client.run_batch and PongVectorEnv against the real pong-server: batches give what single
requests give, with or without the server's "batch" capability; the vector env is K
independent PongEnvs with Gymnasium's next-step autoreset, deterministic, in one batch."""

import numpy as np
import pytest

import pong_client
from pong.v1 import pong_pb2
from pong_client import _native, reset_item, step_item
from pong_client.server_process import ServerProcess

from conftest import binary, python_encodings

HEIGHT, WIDTH = 200, 300
UP, DOWN, STEADY = pong_pb2.ACTION_UP, pong_pb2.ACTION_DOWN, pong_pb2.ACTION_STEADY


def without_batches(client):
    """`client` made to see a server without the "batch" capability: run_batch then sends
    one request per item."""
    capabilities = [c for c in client.server_info.capabilities if c != "batch"]
    client.server_info.ClearField("capabilities")
    client.server_info.capabilities.extend(capabilities)
    assert client.max_batch_items == 0
    return client


def outcome(result):
    """What a user sees of one batch result: the pixels and fields, or the error code."""
    if isinstance(result, pong_client.PongError):
        return ("error", result.code)
    return (pong_client.decode_frame(result.frame).tobytes(), result.world_id, result.reward,
            result.terminated, result.truncated, result.episode, result.step)


def scripted_items(worlds):
    """Resets (one reseeded), steps, and items that fail on their own: a step before the
    first reset, an unknown world, a missing action, a step after the episode's end."""
    a, b, c = worlds
    return [step_item(a, UP),                  # before any reset: FAILED_PRECONDITION
            reset_item(a), reset_item(b, seed=77), step_item(a, DOWN),
            step_item(b, STEADY), step_item(10 ** 6, UP),  # unknown world: NOT_FOUND
            step_item(b, pong_pb2.ACTION_UNSPECIFIED),   # INVALID_ARGUMENT
            reset_item(c)] + [step_item(c, UP)] * 3 + [  # c's episode is 3 steps long
            step_item(c, UP),                  # after truncation: FAILED_PRECONDITION
            step_item(a, UP), reset_item(c), step_item(c, DOWN)]


def run_script(server, native_batches):
    with pong_client.Client(server.endpoint) as client:
        if not native_batches:
            without_batches(client)
        worlds = [client.create_world(seed=s, config={"max_steps": 3} if s == 3 else None)
                  .world_id for s in (1, 2, 3)]
        return [outcome(r) for r in client.run_batch(scripted_items(worlds))], worlds


def test_a_batch_gives_what_single_requests_give(server):
    batched, worlds = run_script(server, native_batches=True)
    pipelined, pipelined_worlds = run_script(server, native_batches=False)
    # The same items as one request each, one at a time, on worlds made the same way.
    with pong_client.Client(server.endpoint) as client:
        ids = [client.create_world(seed=s, config={"max_steps": 3} if s == 3 else None)
               .world_id for s in (1, 2, 3)]
        single = []
        for item in scripted_items(ids):
            kind = item.WhichOneof("kind")
            try:
                if kind == "reset":
                    seed = item.reset.seed if item.reset.HasField("seed") else None
                    single.append(outcome(client.reset(item.reset.world_id, seed)))
                else:
                    single.append(outcome(client.step(item.step.world_id, item.step.action)))
            except pong_client.PongError as error:
                single.append(outcome(error))
    # World ids differ between the three runs; everything else must not.
    def strip(outcomes, world_ids):
        return [o if o[0] == "error" else o[:1] + (world_ids.index(o[1]),) + o[2:]
                for o in outcomes]
    assert strip(batched, worlds) == strip(single, ids)
    assert strip(pipelined, pipelined_worlds) == strip(single, ids)
    codes = [o[1] for o in batched if o[0] == "error"]
    assert codes == [pong_pb2.ERROR_CODE_FAILED_PRECONDITION, pong_pb2.ERROR_CODE_NOT_FOUND,
                     pong_pb2.ERROR_CODE_INVALID_ARGUMENT,
                     pong_pb2.ERROR_CODE_FAILED_PRECONDITION]
    steps = [o[6] for o in batched if o[0] != "error"]
    assert steps == [0, 0, 1, 1, 0, 1, 2, 3, 2, 0, 1]


def test_long_batches_are_split_and_answered_in_order(server):
    with pong_client.Client(server.endpoint) as client:
        limit = client.max_batch_items
        count = max(2 * limit + 3, 150)  # past the limit, and past the pipelining window
        # Few enough steps per world that no episode ends (the puck leaves after ~50).
        n = count // 30 + 1
        worlds = [client.create_world(seed=s).world_id for s in range(n)]
        client.run_batch([reset_item(w) for w in worlds])
        results = client.run_batch([step_item(worlds[i % n], STEADY) for i in range(count)])
        assert [(r.world_id, r.step) for r in results] == [
            (worlds[i % n], i // n + 1) for i in range(count)]
        assert client.run_batch([]) == []
        with pytest.raises(ValueError, match="batch item 1 must be"):
            client.run_batch([reset_item(worlds[0]), pong_pb2.BatchItem()])


def test_batches_serialized_by_hand_are_what_protobuf_reads():
    from pong_client.client import _batch_request, _varint, serialize_batch
    items = [step_item(1, UP), reset_item(2 ** 40, seed=2 ** 64 - 1), reset_item(3),
             step_item(300, pong_pb2.ACTION_UNSPECIFIED)] * 40
    want = pong_pb2.Request()
    want.batch.items.extend(items)
    want.request_id = 2 ** 33 + 5
    data = b"\x08" + _varint(want.request_id) + _batch_request(
        serialize_batch([item.SerializeToString() for item in items]))
    assert pong_pb2.Request.FromString(data) == want
    assert [_varint(n) for n in (0, 127, 128, 300)] == [b"\x00", b"\x7f", b"\x80\x01",
                                                         b"\xac\x02"]


def test_the_server_batches_natively(server):
    with pong_client.Client(server.endpoint) as client:
        info = client.server_info
        assert "batch" in info.capabilities
        assert client.max_batch_items == info.max_batch_items > 0
        assert without_batches(client).max_batch_items == 0


def run_vector(endpoint, actions, num_envs, seed, encoding=pong_pb2.FRAME_ENCODING_PACKED_BITS,
               config=None, client=None, obs_type="pixels"):
    with pong_client.PongVectorEnv(num_envs, endpoint, seed=seed, encoding=encoding,
                                   config=config, client=client, obs_type=obs_type) as envs:
        obs, infos = envs.reset()
        out = [(obs, None, None, None, infos["world_episode"], infos["world_step"])]
        for action in actions:
            obs, rewards, terminations, truncations, infos = envs.step(action)
            out.append((obs, rewards, terminations, truncations, infos["world_episode"],
                        infos["world_step"]))
        return out


def test_the_vector_env_has_gymnasiums_vector_api(server):
    with pong_client.PongVectorEnv(3, server.endpoint, seed=5) as envs:
        assert envs.num_envs == 3
        assert envs.single_action_space.n == 3
        assert envs.single_observation_space.shape == (HEIGHT, WIDTH)
        assert envs.observation_space.shape == (3, HEIGHT, WIDTH)
        assert envs.observation_space.dtype == np.uint8
        assert list(envs.action_space.nvec) == [3, 3, 3]
        assert envs.metadata["autoreset_mode"] == pong_client.AutoresetMode.NEXT_STEP
        assert envs.metadata["autoreset_mode"].value == "NextStep"
        obs, infos = envs.reset()
        assert envs.observation_space.contains(obs)
        assert set(infos) == {"world_id", "_world_id", "world_episode", "_world_episode",
                              "world_step", "_world_step"}
        assert list(infos["world_id"]) == envs.world_ids and infos["_world_id"].all()
        assert list(infos["world_episode"]) == [1, 1, 1]
        assert list(infos["world_step"]) == [0, 0, 0]
        actions = envs.action_space.sample()
        assert envs.action_space.contains(actions)
        obs, rewards, terminations, truncations, infos = envs.step(actions)
        assert obs.shape == (3, HEIGHT, WIDTH) and obs.dtype == np.uint8
        assert rewards.shape == (3,) and rewards.dtype == np.float64
        assert terminations.dtype == truncations.dtype == np.bool_
        assert list(infos["world_step"]) == [1, 1, 1]


def test_gymnasiums_vector_wrappers_accept_the_vector_env(server):
    gymnasium = pytest.importorskip(
        "gymnasium", reason="Gymnasium is not importable here (Debian does not package it): "
        "its vector wrappers were not run")
    from gymnasium.wrappers.vector import RecordEpisodeStatistics

    config = {"max_steps": 30}
    with pong_client.PongVectorEnv(3, server.endpoint, seed=7, config=config) as envs:
        assert isinstance(envs, gymnasium.vector.VectorEnv)
        assert isinstance(envs.single_action_space, gymnasium.spaces.Discrete)
        assert isinstance(envs.action_space, gymnasium.spaces.MultiDiscrete)
        assert isinstance(envs.observation_space, gymnasium.spaces.Box)
        stats = RecordEpisodeStatistics(envs)
        runs = []
        for _ in range(2):  # a reseeded run repeats its infos too
            obs, infos = stats.reset(seed=7)
            run = [infos["world_episode"].tolist()]
            ended = np.zeros(3, dtype=bool)
            for _ in range(40):
                obs, rewards, terminations, truncations, infos = stats.step(
                    np.full(3, pong_client.STEADY))
                run.append((infos["world_episode"].tolist(), infos["world_step"].tolist()))
                if "episode" in infos:
                    done = infos["_episode"]
                    assert (done == (terminations | truncations)).all()
                    assert (infos["episode"]["l"][done] > 0).all()
                    ended |= done
            assert ended.all(), "every world's episode ended and was counted"
            runs.append(run)
        assert runs[0] == runs[1] and runs[0][0] == [1, 1, 1]
        assert len(stats.length_queue) >= 3


def test_each_sub_env_is_a_pong_env_with_next_step_autoreset(server):
    num_envs, seed, max_steps = 3, 20, 25
    config = {"max_steps": max_steps, "random_x_direction": True}
    rng = np.random.default_rng(4)
    actions = rng.integers(3, size=(120, num_envs))
    vector = run_vector(server.endpoint, actions, num_envs, seed, config=config)
    ended = 0
    for i in range(num_envs):
        with pong_client.PongEnv(server.endpoint, seed=seed + i, config=config) as env:
            obs, info = env.reset()
            assert np.array_equal(vector[0][0][i], obs)
            done = False
            for t, action in enumerate(actions[:, i], start=1):
                got_obs, reward, terminated, truncated, episode, step = (
                    x[i] for x in vector[t])
                if done:  # the step after the end: a reset, the action ignored
                    obs, info = env.reset()
                    assert (reward, terminated, truncated) == (0.0, False, False)
                    assert step == 0
                    done = False
                else:
                    obs, want_reward, want_terminated, want_truncated, info = env.step(
                        int(action))
                    assert (reward, terminated, truncated) == (
                        want_reward, want_terminated, want_truncated)
                    done = want_terminated or want_truncated
                    ended += done
                assert np.array_equal(got_obs, obs)
                assert (episode, step) == (info["world_episode"], info["world_step"])
    assert ended >= num_envs * 3, "the episodes must end within the run"


def test_same_seeds_give_the_same_observations(server):
    actions = np.random.default_rng(9).integers(3, size=(60, 4))
    config = {"max_steps": 20}
    runs = [run_vector(server.endpoint, actions, 4, seed=11, config=config) for _ in range(2)]
    for a, b in zip(*runs):
        for x, y in zip(a, b):
            assert x is None and y is None or np.array_equal(x, y)
    other = run_vector(server.endpoint, actions, 4, seed=12, config=config)
    assert not all(np.array_equal(a[0], b[0]) for a, b in zip(runs[0], other))
    # reset(seed=s) replays what construction with seed=s gives.
    with pong_client.PongVectorEnv(4, server.endpoint, seed=0, config=config) as envs:
        envs.reset()
        envs.step(actions[0])
        obs, _ = envs.reset(seed=11)
        assert np.array_equal(obs, runs[0][0][0])
        for t in range(1, 10):
            assert np.array_equal(envs.step(actions[t - 1])[0], runs[0][t][0])
        obs, _ = envs.reset(seed=[11, None, 13, 14])
        assert np.array_equal(obs[0], runs[0][0][0][0])


def test_encodings_and_batch_paths_give_the_same_observations(server):
    actions = np.random.default_rng(3).integers(3, size=(40, 3))
    config = {"max_steps": 15}
    want = run_vector(server.endpoint, actions, 3, seed=6, config=config)
    with pong_client.Client(server.endpoint) as client:
        encodings = python_encodings(client)
    runs = [run_vector(server.endpoint, actions, 3, seed=6, config=config, encoding=encoding)
            for encoding in encodings]
    with pong_client.Client(server.endpoint) as client:
        runs.append(run_vector(server.endpoint, actions, 3, seed=6, config=config,
                               client=without_batches(client)))
    for run in runs:
        for a, b in zip(want, run):
            for x, y in zip(a, b):
                assert x is None and y is None or np.array_equal(x, y)


def test_the_compiled_reader_reads_every_reply_of_a_run_as_pong_pb2(native, server, monkeypatch):
    actions = np.random.default_rng(4).integers(3, size=(40, 3))
    config = {"max_steps": 15}  # autoresets: replies mixing steps and resets
    read = []
    from_reply = pong_client.ObservationBatch.from_reply

    def counted(reply, request_id, count):
        batch = from_reply(reply, request_id, count)
        read.append(batch is not None)
        return batch

    with pong_client.Client(server.endpoint) as client:
        encodings = python_encodings(client)
    for encoding in encodings:
        for obs_type in ("pixels", "packed", "runs"):
            with monkeypatch.context() as patch:
                patch.setattr(pong_client.ObservationBatch, "from_reply", staticmethod(counted))
                compiled = run_vector(server.endpoint, actions, 3, seed=6, config=config,
                                      encoding=encoding, obs_type=obs_type)
            assert read == [True] * (len(actions) + 1)  # the reset and every step
            read.clear()
            with monkeypatch.context() as patch:
                patch.setattr(_native, "library", None)
                parsed = run_vector(server.endpoint, actions, 3, seed=6, config=config,
                                    encoding=encoding, obs_type=obs_type)
            for a, b in zip(compiled, parsed):
                for x, y in zip(a, b):
                    if isinstance(x, pong_client.RowRuns):
                        assert x == y
                    elif x is not None:
                        assert x.dtype == y.dtype and np.array_equal(x, y)


def test_packed_observations_are_the_pixels_packed_with_the_same_autoresets(server):
    num_envs = 5
    actions = np.random.default_rng(12).integers(3, size=(70, num_envs))
    config = {"max_steps": 12, "random_x_direction": True}
    with pong_client.Client(server.endpoint) as client:
        encodings = python_encodings(client)
    for encoding in encodings:
        pixels = run_vector(server.endpoint, actions, num_envs, seed=30, config=config,
                            encoding=encoding)
        packed = run_vector(server.endpoint, actions, num_envs, seed=30, config=config,
                            encoding=encoding, obs_type="packed")
        resets = 0
        for want, got in zip(pixels, packed):
            obs = got[0]
            assert obs.shape == (num_envs, HEIGHT * WIDTH // 8) and obs.dtype == np.uint8
            assert np.array_equal(
                np.unpackbits(obs, axis=1, count=HEIGHT * WIDTH).reshape(want[0].shape),
                want[0])
            for x, y in zip(want[1:], got[1:]):
                assert x is None and y is None or np.array_equal(x, y)
            resets += int((want[5] == 0).sum())
        assert resets > 2 * num_envs, "autoresets must happen within the run"
    with pong_client.PongVectorEnv(2, server.endpoint, obs_type="packed") as envs:
        assert envs.single_observation_space.shape == (HEIGHT * WIDTH // 8,)
        assert envs.observation_space.shape == (2, HEIGHT * WIDTH // 8)
        assert envs.observation_space.contains(envs.reset()[0])
    with pytest.raises(ValueError, match="obs_type must be one of"):
        pong_client.PongVectorEnv(2, server.endpoint, obs_type="bits")


def test_runs_observations_are_the_pixels_runs_with_the_same_autoresets(server):
    num_envs = 4
    actions = np.random.default_rng(13).integers(3, size=(60, num_envs))
    config = {"max_steps": 12, "random_x_direction": True}
    with pong_client.Client(server.endpoint) as client:
        encodings = python_encodings(client)
    for encoding in encodings:
        pixels = run_vector(server.endpoint, actions, num_envs, seed=31, config=config,
                            encoding=encoding)
        runs = run_vector(server.endpoint, actions, num_envs, seed=31, config=config,
                          encoding=encoding, obs_type="runs")
        assert sum(int((want[5] == 0).sum()) for want in pixels[1:]) > num_envs, \
            "autoresets must happen within the run"
        for want, got in zip(pixels, runs):
            obs = got[0]
            assert isinstance(obs, pong_client.RowRuns) and len(obs) == num_envs
            assert obs == pong_client.RowRuns.from_pixels(want[0])
            assert np.array_equal(obs.pixels(), want[0])
            assert np.array_equal(obs.packed(), np.packbits(want[0].reshape(num_envs, -1),
                                                            axis=1))
            for world in range(num_envs):
                assert np.array_equal(obs[world].pixels()[0], want[0][world])
            for x, y in zip(want[1:], got[1:]):
                assert x is None and y is None or np.array_equal(x, y)
    with pong_client.PongVectorEnv(3, server.endpoint, obs_type="runs") as envs:
        assert isinstance(envs.single_observation_space, pong_client.RowRunsSpace)
        obs, _ = envs.reset()
        assert envs.observation_space.contains(obs)
        assert envs.single_observation_space.contains(obs[1])
        assert not envs.observation_space.contains(obs[1])
        assert envs.observation_space.contains(envs.observation_space.sample())


def test_without_copies_the_env_reuses_one_array_with_the_same_contents(server):
    actions = np.random.default_rng(2).integers(3, size=(40, 3))
    config = {"max_steps": 15}
    with pong_client.Client(server.endpoint) as client:
        encodings = python_encodings(client)
    for encoding in encodings:
        for obs_type in ("pixels", "packed"):
            want = run_vector(server.endpoint, actions, 3, seed=8, config=config,
                              encoding=encoding, obs_type=obs_type)
            with pong_client.PongVectorEnv(3, server.endpoint, seed=8, config=config,
                                           encoding=encoding, obs_type=obs_type,
                                           copy=False) as envs:
                obs, _ = envs.reset()
                assert np.array_equal(obs, want[0][0])
                for action, step in zip(actions, want[1:]):
                    got = envs.step(action)
                    assert got[0] is obs, "copy=False returns the same array each step"
                    assert np.array_equal(got[0], step[0])
                    for x, y in zip(got[1:4], step[1:4]):
                        assert np.array_equal(x, y)


def test_batches_split_at_the_servers_limit_give_the_same_run(server):
    actions = np.random.default_rng(5).integers(3, size=(30, 11))
    config = {"max_steps": 10}
    want = run_vector(server.endpoint, actions, 11, seed=3, config=config)
    with ServerProcess(binary("PONG_SERVER"), ["--max-batch-items", "4"]) as small:
        with pong_client.Client(small.endpoint) as client:
            assert client.max_batch_items == 4
        got = run_vector(small.endpoint, actions, 11, seed=3, config=config)
    for a, b in zip(want, got):
        for x, y in zip(a, b):
            assert x is None and y is None or np.array_equal(x, y)


def test_built_batches_are_the_serialized_items():
    from pong_client.batch_builder import BatchBuilder
    from pong_client.client import serialize_batch
    rng = np.random.default_rng(7)
    world_ids = [1, 127, 128, 2 ** 40 + 3, 2 ** 64 - 1, 300, 5]
    wire = np.array([UP, DOWN, STEADY], dtype=np.uint8)
    for limit in (1, 3, 7, 100):
        builder = BatchBuilder(world_ids, limit)
        for _ in range(20):
            actions = wire[rng.integers(3, size=len(world_ids))]
            resets = rng.random(len(world_ids)) < 0.3
            full = rng.random(len(world_ids)) < 0.3  # Step.full_frame, where no reset
            items = [(reset_item(w) if r else step_item(w, int(a), bool(f))).SerializeToString()
                     for w, a, r, f in zip(world_ids, actions, resets, full)]
            want = [(serialize_batch(items[i:i + limit]), len(items[i:i + limit]))
                    for i in range(0, len(items), limit)]
            assert builder.build(actions, resets, full) == want
            if not full.any():
                assert builder.build(actions, resets) == want


def test_the_vector_env_rejects_bad_actions_and_reports_server_errors(server):
    with pong_client.Client(server.endpoint) as client:
        envs = pong_client.PongVectorEnv(2, seed=1, client=client)
        with pytest.raises(pong_client.PongError) as error:
            envs.step([0, 0])  # before reset
        assert error.value.code == pong_pb2.ERROR_CODE_FAILED_PRECONDITION
        envs.reset()
        for bad in ([0], [0, 3], [0, -1], [0.0, 1.0], [True, False], "UP"):
            with pytest.raises(ValueError):
                envs.step(bad)
        envs.step(np.array([2, 1], dtype=np.uint8))
        with pytest.raises(ValueError):
            envs.reset(seed=[1, 2, 3])
        with pytest.raises(ValueError):
            envs.reset(options={"reset_mask": [True, False]})
        world_ids = list(envs.world_ids)
        envs.close()
        assert envs.closed
        open_worlds = [w.world_id for w in client.list_worlds().worlds]
        assert not set(world_ids) & set(open_worlds)
        assert not client.closed  # a borrowed client stays open
        with pytest.raises(pong_client.PongError):
            envs.reset()
        envs.close()  # idempotent
    for bad in (0, -1, 2.0, True):
        with pytest.raises(ValueError):
            pong_client.PongVectorEnv(bad, server.endpoint)
