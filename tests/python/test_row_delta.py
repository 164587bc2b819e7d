"""FRAME_ENCODING_ROW_DELTA worlds through PongEnv and PongVectorEnv, against the real
pong-server: the same observations as PACKED_BITS worlds of the same seed and config, step for
step over episode ends; a lost or wrong base named and recovered from with a full frame; a
malformed delta refused with its world's frame left as it was."""

import os
import signal

import numpy as np
import pytest

import pong_client
from pong.v1 import pong_pb2
from pong_client import _native
from pong_client.frame_cache import FrameCache
from pong_client.obs_type import OBS_TYPES
from pong_client.observation_batch import ObservationBatch

from conftest import binary

PACKED = pong_pb2.FRAME_ENCODING_PACKED_BITS
ROW_DELTA = pong_pb2.FRAME_ENCODING_ROW_DELTA
ROW_RUNS = pong_pb2.FRAME_ENCODING_ROW_RUNS
HEIGHT, WIDTH = 200, 300
# Short episodes, so that a few hundred steps cross many episode ends (truncations, and
# terminations when the puck leaves).
CONFIG = {"max_steps": 40}


def same(a, b):
    """Whether two observations (arrays or RowRuns) are equal."""
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and np.array_equal(a, b)
    return a == b


def same_infos(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("obs_type", OBS_TYPES)
def test_pong_env_row_delta_observations_are_packed_ones_step_for_step(server, obs_type):
    actions = np.random.default_rng(11).integers(3, size=300)
    kwargs = dict(seed=4, config=CONFIG, obs_type=obs_type, render_mode="rgb_array")
    with pong_client.PongEnv(server.endpoint, encoding=ROW_DELTA, **kwargs) as delta, \
            pong_client.PongEnv(server.endpoint, encoding=PACKED, **kwargs) as packed:
        a, b = delta.reset(), packed.reset()
        assert same(a[0], b[0]) and a[1]["world_episode"] == b[1]["world_episode"]
        assert np.array_equal(delta.render(), packed.render())
        ends = 0
        for action in actions.tolist():
            a, b = delta.step(action), packed.step(action)
            assert same(a[0], b[0]), "step observations differ"
            assert a[1:4] == b[1:4]
            assert {k: v for k, v in a[4].items() if k != "world_id"} == \
                {k: v for k, v in b[4].items() if k != "world_id"}
            assert np.array_equal(delta.render(), packed.render())
            if a[2] or a[3]:
                ends += 1
                a, b = delta.reset(), packed.reset()
                assert same(a[0], b[0])
        assert ends >= 5


def run_vector(endpoint, encoding, actions, obs_type, copy=True, client=None, num_envs=3):
    """Every (obs, rewards, terminations, truncations, infos) of a vector run, observations
    copied."""
    with pong_client.PongVectorEnv(num_envs, endpoint, seed=8, config=CONFIG,
                                   encoding=encoding, obs_type=obs_type, copy=copy,
                                   client=client) as envs:
        out = [envs.reset()]
        out[0] = (_copy(out[0][0]), out[0][1])
        for action in actions:
            obs, *rest = envs.step(action)
            out.append((_copy(obs), *[_copy(r) for r in rest[:-1]], rest[-1]))
        return out


def _copy(x):
    return x.copy() if isinstance(x, np.ndarray) else x


@pytest.mark.parametrize("obs_type", OBS_TYPES)
def test_vector_env_row_delta_observations_are_packed_ones_step_for_step(server, obs_type):
    from test_vector_env import without_batches
    actions = np.random.default_rng(12).integers(3, size=(250, 3))
    want = run_vector(server.endpoint, PACKED, actions, obs_type)
    runs = {"batch": run_vector(server.endpoint, ROW_DELTA, actions, obs_type)}
    if obs_type != "runs":
        runs["no copy"] = run_vector(server.endpoint, ROW_DELTA, actions, obs_type, copy=False)
    with pong_client.Client(server.endpoint) as client:
        runs["one request per world"] = run_vector(server.endpoint, ROW_DELTA, actions,
                                                   obs_type, client=without_batches(client))
    ends = sum(int((step[2] | step[3]).sum()) for step in want[1:])
    assert ends >= 10
    for name, run in runs.items():
        assert len(run) == len(want)
        for index, (a, b) in enumerate(zip(want, run)):
            assert same(a[0], b[0]), "%s: step %d observations differ" % (name, index)
            for x, y in zip(a[1:-1], b[1:-1]):
                assert np.array_equal(x, y)
            infos_a = {k: v for k, v in a[-1].items() if k != "world_id"}
            infos_b = {k: v for k, v in b[-1].items() if k != "world_id"}
            assert same_infos(infos_a, infos_b)


def test_split_batches_row_delta_gives_the_packed_run():
    from pong_client.server_process import ServerProcess
    actions = np.random.default_rng(13).integers(3, size=(120, 7))
    with ServerProcess(binary("PONG_SERVER"), ["--max-batch-items", "3"]) as small:
        want = run_vector(small.endpoint, PACKED, actions, "pixels", num_envs=7)
        run = run_vector(small.endpoint, ROW_DELTA, actions, "pixels", num_envs=7)
    for a, b in zip(want, run):
        assert np.array_equal(a[0], b[0])


def test_a_delta_against_another_frame_is_named_and_the_next_step_asks_a_full_frame(server):
    with pong_client.PongEnv(server.endpoint, seed=3, encoding=ROW_DELTA) as delta, \
            pong_client.PongEnv(server.endpoint, seed=3) as packed:
        delta.reset(), packed.reset()
        for _ in range(3):
            delta.step(pong_client.UP), packed.step(pong_client.UP)
        # A step the environment does not see (its frame, number 5, goes elsewhere): the
        # env's next frame is a delta against frame 5, and the env holds frame 4.
        for env in (delta, packed):
            env.client.step(env.world_id, pong_pb2.ACTION_DOWN)
        with pytest.raises(pong_client.FrameError,
                           match=r"world %d: frame 6 is FRAME_ENCODING_ROW_DELTA against frame "
                                 r"5, but this environment holds frame 4; the next step asks a "
                                 r"full frame" % delta.world_id):
            delta.step(pong_client.DOWN)
        packed.step(pong_client.DOWN)
        # The next step asks the frame whole (else it would be a delta against frame 6, which
        # the env does not hold, and fail again); the run goes on as the packed one.
        for action in [pong_client.STEADY] * 3 + [pong_client.UP] * 3:
            a, b = delta.step(action), packed.step(action)
            assert np.array_equal(a[0], b[0])


def test_the_vector_env_names_the_world_that_lost_its_base_and_recovers_it(server):
    rng = np.random.default_rng(5)
    with pong_client.PongVectorEnv(4, server.endpoint, seed=2, encoding=ROW_DELTA) as delta, \
            pong_client.PongVectorEnv(4, server.endpoint, seed=2) as packed:
        delta.reset(), packed.reset()
        for envs in (delta, packed):
            envs.client.step(envs.world_ids[2], pong_pb2.ACTION_UP)
        actions = rng.integers(3, size=4)
        with pytest.raises(pong_client.FrameError,
                           match=r"world %d: frame 3 is FRAME_ENCODING_ROW_DELTA against frame "
                                 r"2, but this environment holds frame 1; the next step asks a "
                                 r"full frame$" % delta.world_ids[2]):
            delta.step(actions)
        packed.step(actions)
        for _ in range(60):
            actions = rng.integers(3, size=4)
            a, b = delta.step(actions), packed.step(actions)
            assert np.array_equal(a[0], b[0])
            assert np.array_equal(a[2], b[2]) and np.array_equal(a[3], b[3])


def corrupt_steps(env, world_index, data):
    """Makes `env`'s next Batch reply carry `data` as world `world_index`'s frame data, once:
    the real server's reply, altered in the client as a broken server or link would."""
    client = env.client
    original = client.run_serialized_batches

    def corrupted(batches):
        client.run_serialized_batches = original
        batch = original(batches)
        begins = np.cumsum(batch.data_size) - batch.data_size
        pieces = [batch.data[b:b + s] for b, s in zip(begins, batch.data_size)]
        pieces[world_index] = np.frombuffer(data, dtype=np.uint8)
        fields = {name: getattr(batch, name) for name in ObservationBatch.__slots__}
        fields["data"] = np.concatenate(pieces)
        fields["data_size"] = np.array([p.size for p in pieces], dtype=np.int64)
        return ObservationBatch(**fields)
    client.run_serialized_batches = corrupted


def test_a_malformed_delta_is_refused_and_the_world_recovers_with_a_full_frame(server):
    with pong_client.PongVectorEnv(3, server.endpoint, seed=9, encoding=ROW_DELTA) as delta, \
            pong_client.PongVectorEnv(3, server.endpoint, seed=9) as packed:
        delta.reset(), packed.reset()
        steady = np.full(3, pong_client.STEADY)
        delta.step(steady), packed.step(steady)
        # Row 250 of a 200-row frame.
        corrupt_steps(delta, 1, bytes([250, 1]) + bytes([0, 1, 4]))
        with pytest.raises(pong_client.FrameError,
                           match=r"world %d: FRAME_ENCODING_ROW_DELTA frame 3: 300 x 200 "
                                 r"ROW_DELTA data lists row 250, past the height; the next "
                                 r"step asks a full frame" % delta.world_ids[1]):
            delta.step(steady)
        packed.step(steady)
        for action in [pong_client.UP] * 5 + [pong_client.DOWN] * 5:
            a, b = delta.step(np.full(3, action)), packed.step(np.full(3, action))
            assert np.array_equal(a[0], b[0])


def test_a_timed_out_reply_names_the_frame_it_lost():
    from pong_client.server_process import ServerProcess
    with ServerProcess(binary("PONG_SERVER")) as process, \
            pong_client.PongEnv(process.endpoint, seed=1, encoding=ROW_DELTA,
                                timeout_ms=300) as env:
        env.reset()
        env.step(pong_client.UP)
        os.kill(process.process.pid, signal.SIGSTOP)
        try:
            with pytest.raises(pong_client.PongTimeout,
                               match=r"no reply to step within 300 ms; the frame of ROW_DELTA "
                                     r"world %d \(holding frame 2\) is lost: after a timeout "
                                     r"the connection is new and the server no longer takes "
                                     r"the world as this client's: create it again"
                                     % env.world_id):
                env.step(pong_client.UP)
        finally:
            os.kill(process.process.pid, signal.SIGCONT)
        assert env._frames.wants_full_frame().all()


def test_a_failed_batch_loses_every_frame_and_the_next_step_asks_them_whole(server):
    # World 0 is run to its episode's end behind the env's back: the env's next step fails
    # for it (FAILED_PRECONDITION) and the frames the other worlds' items brought are lost.
    config = {"max_steps": 6}
    with pong_client.PongVectorEnv(3, server.endpoint, seed=4, config=config,
                                   encoding=ROW_DELTA) as delta, \
            pong_client.PongVectorEnv(3, server.endpoint, seed=4, config=config) as packed:
        delta.reset(), packed.reset()
        steady = np.full(3, pong_client.STEADY)
        for envs in (delta, packed):
            envs.step(steady)
            for _ in range(5):
                envs.client.step(envs.world_ids[0], pong_pb2.ACTION_UP)
        with pytest.raises(pong_client.PongError) as raised:
            delta.step(steady)
        assert raised.value.code == pong_pb2.ERROR_CODE_FAILED_PRECONDITION
        assert ("the frames of ROW_DELTA worlds %s (holding frames 2, 2, 2) are lost: the next "
                "step asks each a full frame" % ", ".join(map(str, delta.world_ids))
                ) in str(raised.value)
        with pytest.raises(pong_client.PongError):
            packed.step(steady)
        for envs in (delta, packed):
            envs.client.reset(envs.world_ids[0])
        for action in [pong_client.DOWN] * 3 + [pong_client.UP] * 3:
            a, b = delta.step(np.full(3, action)), packed.step(np.full(3, action))
            assert np.array_equal(a[0], b[0])


# -- the decoder, fuzzed ---------------------------------------------------------------------

def reference_delta(base, data, width, height):
    """The pixels of ROW_DELTA `data` (bytes) applied to `base` ((height, width) 0/1), read
    straight from docs/protocol.md; None when the data is malformed."""
    out = base.copy()
    at = 0

    def varint():
        nonlocal at
        value = shift = 0
        for _ in range(5):
            if at >= len(data):
                return None
            byte = data[at]
            at += 1
            value |= (byte & 0x7F) << shift
            shift += 7
            if byte < 0x80:
                return value
        return None
    row = -1
    while at < len(data):
        skip = varint()
        if skip is None or row + 1 + skip >= height:
            return None
        row += 1 + skip
        count = varint()
        if count is None:
            return None
        out[row] = 0
        x = 0
        for _ in range(count):
            run_skip, length = varint(), varint()
            if run_skip is None or length is None or length == 0 or x + run_skip + length > width:
                return None
            x += run_skip
            out[row, x:x + length] = 1
            x += length
    return out


def recorded_frames(endpoint, steps=60):
    """(key frame, [delta frames]) of a ROW_DELTA world, with the PACKED_BITS frames of the
    same world (same seed) as the truth."""
    with pong_client.Client(endpoint) as client:
        worlds = [client.create_world(seed=21, encoding=e).world_id for e in (ROW_DELTA, PACKED)]
        rng = np.random.default_rng(0)
        frames = [[client.reset(w).frame] for w in worlds]
        for action in rng.integers(1, 4, size=steps).tolist():
            for w, out in zip(worlds, frames):
                out.append(client.step(w, action).frame)
    return frames


def take(cache, frame, world_id=1):
    observation = pong_pb2.Observation(world_id=world_id)
    observation.frame.CopyFrom(frame)
    cache.take(ObservationBatch.from_observations((observation,)))


@pytest.mark.parametrize("packed", [True, False])
def test_recorded_deltas_decode_to_the_packed_frames(server, packed):
    delta, truth = recorded_frames(server.endpoint)
    assert delta[0].encoding == ROW_RUNS and delta[0].number == 1
    assert all(f.encoding == ROW_DELTA for f in delta[1:])
    assert sum(len(f.data) for f in delta[1:]) < sum(len(f.data) for f in truth[1:]) / 20
    cache = FrameCache([1], HEIGHT, WIDTH, packed=packed)
    for d, p in zip(delta, truth):
        take(cache, d)
        assert cache.packed_frame(0).tobytes() == p.data


@pytest.mark.parametrize("packed", [True, False])
def test_fuzzed_deltas_raise_frame_error_or_decode_as_the_reference(server, monkeypatch,
                                                                    packed):
    delta, _ = recorded_frames(server.endpoint, steps=20)
    rng = np.random.default_rng(1)
    native = _native.library is not None
    refused = 0
    for trial in range(300):
        index = int(rng.integers(1, len(delta)))
        data = bytearray(delta[index].data or b"\x00\x00")
        for _ in range(int(rng.integers(1, 4))):
            what = rng.integers(4)
            if what == 0:
                data[int(rng.integers(len(data)))] = int(rng.integers(256))
            elif what == 1 and len(data) > 1:
                del data[int(rng.integers(1, len(data))):]
            elif what == 2:
                data.insert(int(rng.integers(len(data) + 1)), int(rng.integers(256)))
            else:
                data += bytes(rng.integers(256, size=int(rng.integers(1, 4))).tolist())
        frame = pong_pb2.Frame(width=WIDTH, height=HEIGHT, encoding=ROW_DELTA,
                               data=bytes(data), number=delta[index].number)
        results = []
        for compiled in ([True, False] if native else [False]):
            if not compiled:
                monkeypatch.setattr(_native, "library", None)
            cache = FrameCache([1], HEIGHT, WIDTH, packed=packed)
            for f in delta[:index]:
                take(cache, f)
            base = cache.packed_frame(0)
            try:
                take(cache, frame)
                results.append(("ok", cache.packed_frame(0).tobytes()))
            except pong_client.FrameError as error:
                assert "world 1: FRAME_ENCODING_ROW_DELTA frame %d: 300 x 200 ROW_DELTA " \
                       % frame.number in str(error)
                assert str(error).endswith("; the next step asks a full frame")
                # The world holds no base: the next delta is refused, never drawn.
                assert cache.wants_full_frame()[0]
                if index + 1 < len(delta):
                    with pytest.raises(pong_client.FrameError, match="holds no frame"):
                        take(cache, delta[index + 1])
                results.append(("error", str(error)))
            monkeypatch.undo()
        pixels = np.unpackbits(base, count=HEIGHT * WIDTH).reshape(HEIGHT, WIDTH)
        want = reference_delta(pixels, bytes(data), WIDTH, HEIGHT)
        if want is None:
            assert results[0][0] == "error", "trial %d: %r decoded" % (trial, bytes(data))
            refused += 1
        else:
            assert results[0] == ("ok", np.packbits(want.reshape(-1)).tobytes()), \
                "trial %d: %r" % (trial, bytes(data))
        assert all(r == results[0] for r in results), "the compiled and numpy paths differ"
    assert refused > 50


def test_decode_frame_refuses_a_delta_without_its_base():
    frame = pong_pb2.Frame(width=10, height=3, encoding=ROW_DELTA, data=b"", number=2)
    with pytest.raises(pong_client.FrameError, match="ROW_DELTA.*PongEnv or PongVectorEnv"):
        pong_client.decode_frame(frame)
