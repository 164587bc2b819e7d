"""Frame decoding without a server: ROW_RUNS against a reference encoder written here, the
batched decoder against the one-frame decoder, and malformed data rejected with clear errors."""

import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

import pong_client
from pong.v1 import pong_pb2
from pong_client import _native
from pong_client import row_runs as row_runs_module
from pong_client.frames import decode_frames

ROW_RUNS = pong_pb2.FRAME_ENCODING_ROW_RUNS


def varint(n):
    """protobuf's base-128 varint of n >= 0."""
    out = bytearray()
    while True:
        low, n = n & 0x7F, n >> 7
        out.append(low | (0x80 if n else 0))
        if not n:
            return bytes(out)


def row_runs(pixels):
    """The ROW_RUNS encoding of a (height, width) 0/1 array, pixel by pixel: maximal runs."""
    out = bytearray()
    for row in pixels.tolist():
        runs, x = [], 0
        while x < len(row):
            if row[x]:
                start = x
                while x < len(row) and row[x]:
                    x += 1
                runs.append((start, x))
            else:
                x += 1
        out += varint(len(runs))
        previous_end = 0
        for start, end in runs:
            out += varint(start - previous_end) + varint(end - start)
            previous_end = end
    return bytes(out)


def frame(data, width, height, encoding=ROW_RUNS):
    return pong_pb2.Frame(width=width, height=height, encoding=encoding, data=data)


def rows(*row_data, width=8):
    """A ROW_RUNS frame of one row per argument, each a list of varint values."""
    return frame(b"".join(b"".join(varint(v) for v in row) for row in row_data), width,
                 len(row_data))


def pong_like(rng, height=200, width=300):
    """Walls, two paddles, a puck and pixel noise: the shapes a Pong frame holds."""
    pixels = (rng.random((height, width)) < 0.01).astype(np.uint8)
    pixels[:2] = pixels[-2:] = 1
    paddle = min(30, height // 2)
    top = rng.integers(2, height - paddle - 2)
    pixels[top:top + paddle, 10:14] = pixels[top:top + paddle, width - 14:width - 10] = 1
    y, x = rng.integers(2, height - 6), rng.integers(0, width - 4)
    pixels[y:y + 4, x:x + 4] = 1
    return pixels


def test_row_runs_decode_the_pixels_the_reference_encoder_encoded():
    rng = np.random.default_rng(11)
    cases = [pong_like(rng) for _ in range(3)]
    cases += [(rng.random(shape) < p).astype(np.uint8)
              for shape, p in (((1, 1), 1.0), ((1, 1), 0.0), ((3, 1000), 0.5), ((7, 13), 0.3),
                               ((40, 129), 0.9), ((5, 300), 0.0))]
    full = np.ones((4, 200), dtype=np.uint8)  # runs that end exactly at the width
    full[1, :100] = 0
    cases.append(full)
    for pixels in cases:
        height, width = pixels.shape
        decoded = pong_client.decode_frame(frame(row_runs(pixels), width, height))
        assert decoded.dtype == np.uint8 and decoded.shape == (height, width)
        assert np.array_equal(decoded, pixels)
        packed = frame(np.packbits(pixels).tobytes(), width, height,
                       pong_pb2.FRAME_ENCODING_PACKED_BITS)
        assert np.array_equal(pong_client.decode_frame(packed), decoded)


def test_a_pong_frame_takes_a_few_hundred_bytes():
    pixels = np.zeros((200, 300), dtype=np.uint8)
    pixels[:2] = pixels[-2:] = 1
    pixels[85:115, 10:14] = pixels[85:115, 286:290] = 1
    pixels[98:102, 148:152] = 1
    assert 300 <= len(row_runs(pixels)) <= 400  # against 7,500 bytes bit-packed


def test_batched_decoding_equals_frame_by_frame_decoding():
    rng = np.random.default_rng(5)
    images = [pong_like(rng, 50, 70) for _ in range(9)]
    for encoding, encode in ((ROW_RUNS, row_runs),
                             (pong_pb2.FRAME_ENCODING_PACKED_BITS,
                              lambda p: np.packbits(p).tobytes()),
                             (pong_pb2.FRAME_ENCODING_BYTES, lambda p: p.tobytes())):
        frames = [frame(encode(p), 70, 50, encoding) for p in images]
        batch = decode_frames(frames)
        assert batch.shape == (9, 50, 70) and batch.dtype == np.uint8
        assert batch.flags.writeable
        assert np.array_equal(batch, np.stack(images))
        assert np.array_equal(batch[4], pong_client.decode_frame(frames[4]))


def test_small_and_large_row_runs_batches_decode_alike():
    # A large batch (over 100 values per row index) walks its rows one by one, a small one
    # by pointer doubling; both give each frame's own pixels and runs.
    rng = np.random.default_rng(8)
    images = [pong_like(rng, 20, 40) for _ in range(120)]
    frames = [frame(row_runs(p), 40, 20) for p in images]
    assert sum(len(f.data) for f in frames) > 100 * 20
    assert np.array_equal(decode_frames(frames), np.stack(images))
    runs = pong_client.decode_runs(frames)
    for index in (0, 57, 119):
        assert runs[index] == pong_client.decode_runs(frames[index:index + 1])
        assert np.array_equal(runs[index].pixels()[0], images[index])


def test_a_batch_of_observations_decodes_as_its_frames():
    from pong_client.frames import decode_batch
    from pong_client.observation_batch import ObservationBatch
    rng = np.random.default_rng(6)
    images = [pong_like(rng, 30, 44) for _ in range(5)]
    for encoding, encode in ((ROW_RUNS, row_runs),
                             (pong_pb2.FRAME_ENCODING_PACKED_BITS,
                              lambda p: np.packbits(p).tobytes()),
                             (pong_pb2.FRAME_ENCODING_BYTES, lambda p: p.tobytes())):
        observations = [pong_pb2.Observation(world_id=2 ** 63 + i, reward=i - 1.0, step=i,
                                             episode=3, terminated=i == 2, truncated=i == 4,
                                             frame=frame(encode(p), 44, 30, encoding))
                        for i, p in enumerate(images)]
        batch = ObservationBatch.from_observations(observations)
        assert batch.world_id.dtype == np.uint64 and batch.world_id[4] == 2 ** 63 + 4
        assert batch.reward.tolist() == [-1.0, 0.0, 1.0, 2.0, 3.0]
        assert batch.terminated.tolist() == [False, False, True, False, False]
        assert batch.truncated.tolist() == [False, False, False, False, True]
        assert batch.step.tolist() == list(range(5)) and batch.episode.tolist() == [3] * 5
        pixels = decode_batch(batch)
        assert np.array_equal(pixels, np.stack(images))
        assert np.array_equal(pixels, decode_frames([o.frame for o in observations]))
        packed = decode_batch(batch, packed=True)
        assert packed.shape == (5, 30 * 44 // 8) and packed.flags.writeable
        assert np.array_equal(packed, np.packbits(np.stack(images).reshape(5, -1), axis=1))
        assert np.array_equal(pong_client.decode_frame(observations[1].frame, packed=True),
                              packed[1])
        halves = ObservationBatch.concatenate(
            [ObservationBatch.from_observations(observations[:2]),
             ObservationBatch.from_observations(observations[2:])])
        assert np.array_equal(decode_batch(halves, packed=True), packed)
    observations[3].frame.height = 31
    with pytest.raises(ValueError, match="frame 3 of 5 is 44 x 31 BYTES"):
        decode_batch(ObservationBatch.from_observations(observations))


def test_packed_decoding_of_sizes_not_a_multiple_of_eight():
    pixels = (np.random.default_rng(4).random((7, 13)) < 0.4).astype(np.uint8)
    for data, encoding in ((row_runs(pixels), ROW_RUNS),
                           (np.packbits(pixels).tobytes(), pong_pb2.FRAME_ENCODING_PACKED_BITS),
                           (pixels.tobytes(), pong_pb2.FRAME_ENCODING_BYTES)):
        packed = pong_client.decode_frame(frame(data, 13, 7, encoding), packed=True)
        assert packed.shape == (12,)
        assert np.array_equal(packed, np.packbits(pixels))
        assert np.array_equal(pong_client.decode_frame(frame(data, 13, 7, encoding)), pixels)


def test_zero_skips_and_long_varints_still_decode():
    # Runs [1, 3) and [3, 4) touch (skip 0), and 5-byte varints of small values are valid.
    decoded = pong_client.decode_frame(rows([2, 1, 2, 0, 1], [1, 0, 8], width=8))
    assert decoded.tolist() == [[0, 1, 1, 1, 0, 0, 0, 0], [1] * 8]
    padded = frame(b"\x81\x80\x80\x80\x00\x02\x83\x80\x00", 8, 1)
    assert pong_client.decode_frame(padded).tolist() == [[0, 0, 1, 1, 1, 0, 0, 0]]


MALFORMED = [
    (rows([1, 2, 0], width=8), "run 0 of row 0 has length 0"),
    (rows([0], [2, 1, 2, 3, 3], width=8), "run 1 of row 1 ends at x = 9, past the width"),
    (rows([1, 0, 9], width=8), "run 0 of row 0 ends at x = 9, past the width"),
    (rows([0], [2, 1, 2], width=8), "truncated: it ends inside row 1"),
    (frame(b"\x00", 8, 2), "truncated: 1 bytes for 2 rows"),
    (frame(b"\x00\x00\x00", 8, 2), "bytes after the last row"),
    (frame(b"\x01\x80", 8, 1), "truncated inside a varint"),
    (frame(b"\x01\x80\x80\x80\x80\x80\x00\x01", 8, 1), "varint longer than 5 bytes"),
    # A run count of 2^34 (a 5-byte varint) must not wrap around into a valid-looking row.
    (frame(b"\x80\x80\x80\x80\x40\x01\x01", 8, 1), "truncated: it ends inside row 0"),
    (frame(b"", 8, 1), "truncated"),
    (frame(b"\x00", 0, 1), "not a frame size"),
    (frame(b"\x00", 20000, 1), "not a frame size"),
]


@pytest.mark.parametrize("bad, message", MALFORMED)
def test_malformed_row_runs_are_clear_value_errors(bad, message):
    with pytest.raises(ValueError, match=message) as error:
        pong_client.decode_frame(bad)
    assert isinstance(error.value, pong_client.PongError)
    assert "ROW_RUNS" in str(error.value) or "frame size" in str(error.value)


def test_row_delta_frames_are_refused_naming_row_runs():
    # ROW_DELTA is stateful (the rows changed since the world's previous frame): this
    # decoder keeps no previous frame, so it says which encoding to ask instead.
    frame = pong_pb2.Frame(width=10, height=3, encoding=pong_pb2.FRAME_ENCODING_ROW_DELTA,
                           data=bytes([1, 1, 2, 3]), number=2)
    for decode in (lambda: pong_client.decode_frame(frame),
                   lambda: pong_client.decode_runs([frame])):
        with pytest.raises(pong_client.FrameError, match="ROW_DELTA.*create the world with "
                           "FRAME_ENCODING_ROW_RUNS"):
            decode()


def test_every_truncation_of_a_frame_is_rejected():
    pixels = pong_like(np.random.default_rng(2), 20, 150)
    data = row_runs(pixels)
    for end in range(len(data)):
        with pytest.raises(ValueError):
            pong_client.decode_frame(frame(data[:end], 150, 20))
    with pytest.raises(ValueError, match="bytes after the last row"):
        pong_client.decode_frame(frame(data + b"\x00", 150, 20))


def test_a_bad_frame_in_a_batch_is_named():
    rng = np.random.default_rng(3)
    good = [frame(row_runs(pong_like(rng, 20, 40)), 40, 20) for _ in range(4)]
    # Moving the last byte of frame 1 to frame 2 keeps the whole stream well-formed; only the
    # frame boundaries tell that frames 1 and 2 are broken.
    shifted = [good[0], frame(good[1].data[:-1], 40, 20),
               frame(good[1].data[-1:] + good[2].data, 40, 20), good[3]]
    with pytest.raises(ValueError, match="bad frame 1 of 4: .* truncated"):
        decode_frames(shifted)
    mixed = good[:2] + [frame(good[2].data, 40, 21)]
    with pytest.raises(ValueError, match="frame 2 of 3 is 40 x 21 ROW_RUNS"):
        decode_frames(mixed)
    with pytest.raises(ValueError, match="bad frame 1 of 2: 40 x 20 PACKED_BITS needs 100"):
        decode_frames([frame(bytes(100), 40, 20, pong_pb2.FRAME_ENCODING_PACKED_BITS),
                       frame(bytes(99), 40, 20, pong_pb2.FRAME_ENCODING_PACKED_BITS)])


def test_row_runs_read_as_runs_are_the_frames_runs():
    rng = np.random.default_rng(6)
    for height, width in ((200, 300), (7, 13), (1, 1), (5, 64)):
        pixels = np.stack([pong_like(rng, height, width) if height > 20 else
                           (rng.random((height, width)) < 0.4).astype(np.uint8)
                           for _ in range(3)])
        frames = [frame(row_runs(p), width, height) for p in pixels]
        runs = pong_client.decode_runs(frames)
        assert runs == pong_client.RowRuns.from_pixels(pixels)
        assert np.array_equal(runs.pixels(), pixels)
        assert np.array_equal(runs.packed(), np.packbits(pixels.reshape(3, -1), axis=1))
        assert runs[2] == pong_client.RowRuns.from_pixels(pixels[2])
        for encoding in (pong_pb2.FRAME_ENCODING_PACKED_BITS, pong_pb2.FRAME_ENCODING_BYTES):
            data = [np.packbits(p).tobytes() if encoding == pong_pb2.FRAME_ENCODING_PACKED_BITS
                    else p.tobytes() for p in pixels]
            assert pong_client.decode_runs([frame(d, width, height, encoding)
                                            for d in data]) == runs


def test_runs_are_kept_as_sent_and_painted_bit_exact():
    # Touching runs (skip 0) stay two runs; both paint the same pixels as one would.
    runs = pong_client.decode_runs([rows([2, 1, 2, 0, 1], [1, 0, 8], width=8)])
    assert (runs.y.tolist(), runs.x.tolist(), runs.length.tolist()) == (
        [0, 0, 1], [1, 3, 0], [2, 1, 8])
    assert runs.pixels()[0].tolist() == [[0, 1, 1, 1, 0, 0, 0, 0], [1] * 8]
    assert pong_client.RowRunsSpace(2, 8).contains(runs)
    # Runs inside one byte, across bytes and ending on byte boundaries, in packed bits.
    rng = np.random.default_rng(7)
    for _ in range(200):
        height, width = rng.integers(1, 6), rng.integers(1, 40)
        pixels = (rng.random((2, height, width)) < rng.random()).astype(np.uint8)
        runs = pong_client.RowRuns.from_pixels(pixels)
        assert np.array_equal(runs.packed(), np.packbits(pixels.reshape(2, -1), axis=1))
        assert np.array_equal(runs.pixels(), pixels)


# The compiled ROW_RUNS decoder (pong_client/_native.py) against the numpy parser: every
# decoder of row_runs.py run both ways on the same bytes must give the same arrays, or the
# same FrameError text.

def outcomes(data, sizes, width, height):
    """What parse_row_runs and paint_row_runs (pixels, packed) give for the batch: each result
    as (shape, bytes) of its arrays, or its FrameError's text."""
    data = np.frombuffer(data, dtype=np.uint8)
    sizes = np.asarray(sizes, dtype=np.int64)
    calls = (lambda: row_runs_module.parse_row_runs(data, sizes, width, height),
             lambda: row_runs_module.paint_row_runs(data, sizes, width, height),
             lambda: row_runs_module.paint_row_runs(data, sizes, width, height, packed=True))
    results = []
    for call in calls:
        try:
            result = call()
        except pong_client.FrameError as error:
            results.append("FrameError: %s" % error)
            continue
        arrays = ((result.offsets, result.y, result.x, result.length)
                  if isinstance(result, pong_client.RowRuns) else (result,))
        results.append([(a.dtype.str, a.shape, a.tobytes()) for a in arrays])
    return results


def both_ways(monkeypatch, data, sizes, width, height):
    """outcomes() with the compiled decoder, then with the numpy parser."""
    compiled = outcomes(data, sizes, width, height)
    with monkeypatch.context() as patch:
        patch.setattr(_native, "library", None)
        return compiled, outcomes(data, sizes, width, height)


def test_the_compiled_decoder_decodes_random_frames_as_numpy(native, monkeypatch):
    rng = np.random.default_rng(11)
    for _ in range(60):
        height, width = int(rng.integers(1, 30)), int(rng.integers(1, 70))
        count = int(rng.integers(1, 6))
        pixels = (rng.random((count, height, width)) < rng.random()).astype(np.uint8)
        datas = [row_runs(p) for p in pixels]
        compiled, numpy = both_ways(monkeypatch, b"".join(datas), [len(d) for d in datas],
                                    width, height)
        assert compiled == numpy
        assert not any(isinstance(result, str) for result in compiled)
    datas = [row_runs(pong_like(rng)) for _ in range(16)]
    compiled, numpy = both_ways(monkeypatch, b"".join(datas), [len(d) for d in datas], 300, 200)
    assert compiled == numpy


@pytest.mark.parametrize("bad, message", [
    case for case in MALFORMED if case[0].width and case[0].width <= 16384])
def test_the_compiled_decoder_rejects_malformed_frames_as_numpy(native, monkeypatch, bad,
                                                                message):
    compiled, numpy = both_ways(monkeypatch, bad.data, [len(bad.data)], bad.width, bad.height)
    assert compiled == numpy
    assert compiled == [compiled[0]] * 3 and re.search(message, compiled[0])


def test_the_compiled_decoder_rejects_broken_batches_as_numpy(native, monkeypatch):
    rng = np.random.default_rng(12)
    datas = [row_runs(pong_like(rng, 20, 40)) for _ in range(4)]
    good = b"".join(datas)
    sizes = [len(d) for d in datas]
    # Every truncation of the batch, frame boundaries moved, and random bytes overwritten.
    cases = [(good[:end], sizes[:-1] + [sizes[-1] - len(good) + end])
             for end in range(len(good) - sizes[-1], len(good) + 1)]
    cases += [(good, [sizes[0], sizes[1] - 1, sizes[2] + 1, sizes[3]]),
              (good, [sizes[0] + 2, sizes[1] - 2] + sizes[2:]), (good, [0, sizes[0]] + [
                  sizes[1] + sizes[2], sizes[3]]), (good + b"\x00", sizes[:-1] + [sizes[-1] + 1])]
    for _ in range(300):
        broken = bytearray(good)
        for at in rng.integers(0, len(good), size=rng.integers(1, 4)):
            broken[at] = rng.choice([0, 1, 2, 0x7F, 0x80, 0xFF, int(rng.integers(256))])
        cases.append((bytes(broken), sizes))
    rejected = 0
    for data, frame_sizes in cases:
        compiled, numpy = both_ways(monkeypatch, data, frame_sizes, 40, 20)
        assert compiled == numpy, (data, frame_sizes)
        rejected += isinstance(compiled[0], str)
    assert rejected > len(cases) // 2


def random_packed_frames(rng):
    """(height, width, pixels, packed): 1-4 random frames of up to 70 x 11 pixels (0/1, sparse
    to full, whole lit rows among them) and the same frames in the PACKED_BITS layout with
    random padding bits set, which every decoder must ignore."""
    height, width = int(rng.integers(1, 12)), int(rng.integers(1, 70))
    count = int(rng.integers(1, 5))
    pixels = (rng.random((count, height, width)) < rng.choice([0.01, 0.3, 0.9, 1.0]))
    pixels[:, rng.random(height) < 0.2] = 1
    pixels = pixels.astype(np.uint8)
    packed = np.packbits(pixels.reshape(count, -1), axis=1)
    padding = packed.shape[1] * 8 - height * width
    packed[:, -1] |= rng.integers(256, dtype=np.uint8) & ((1 << padding) - 1)
    return height, width, pixels, packed


def test_the_compiled_decoder_finds_the_runs_of_packed_frames_as_numpy(native, monkeypatch):
    rng = np.random.default_rng(13)
    for _ in range(300):
        height, width, pixels, packed = random_packed_frames(rng)
        compiled = pong_client.RowRuns.from_packed(packed, height, width)
        with monkeypatch.context() as patch:
            patch.setattr(_native, "library", None)
            assert compiled == pong_client.RowRuns.from_packed(packed, height, width)
        assert compiled == pong_client.RowRuns.from_pixels(pixels)
    with pytest.raises(ValueError, match="take 2 bytes each, got 3"):
        pong_client.RowRuns.from_packed(np.zeros((1, 3), dtype=np.uint8), 2, 8)


def test_the_compiled_decoder_unpacks_packed_frames_as_numpy(native, monkeypatch):
    rng = np.random.default_rng(14)
    for _ in range(200):
        height, width, pixels, packed = random_packed_frames(rng)
        frames = [frame(row.tobytes(), width, height, pong_pb2.FRAME_ENCODING_PACKED_BITS)
                  for row in packed]
        out = np.full(pixels.shape, 7, dtype=np.uint8)
        assert decode_frames(frames, out=out) is out
        assert np.array_equal(out, pixels)
        with monkeypatch.context() as patch:
            patch.setattr(_native, "library", None)
            assert np.array_equal(decode_frames(frames), pixels)


def batch_reply(observations, request_id):
    """A serialized Response to a Batch: an Observation per item, or an Error for None."""
    response = pong_pb2.Response(request_id=request_id)
    for observation in observations:
        result = response.batch.results.add()
        if observation is None:
            result.error.code = pong_pb2.ERROR_CODE_NOT_FOUND
        else:
            result.observation.CopyFrom(observation)
    return response.SerializeToString()


def test_the_compiled_reader_reads_batch_replies_as_pong_pb2(native):
    from pong_client.observation_batch import ObservationBatch
    rng = np.random.default_rng(15)
    observations = []
    for index, encoding in enumerate((ROW_RUNS, pong_pb2.FRAME_ENCODING_PACKED_BITS,
                                      pong_pb2.FRAME_ENCODING_BYTES)):
        pixels = (rng.random((9, 20)) < 0.3).astype(np.uint8)
        data = {ROW_RUNS: row_runs(pixels), pong_pb2.FRAME_ENCODING_BYTES: pixels.tobytes()}.get(
            encoding, np.packbits(pixels).tobytes())
        observations.append(pong_pb2.Observation(
            world_id=2 ** 64 - 1 - index, frame=frame(data, 20, 9, encoding), reward=-1.0 * index,
            terminated=index == 1, truncated=index == 2, episode=2 ** 32 - 1, step=index))
    observations.append(pong_pb2.Observation(world_id=5))  # no frame at all
    reply = batch_reply(observations, request_id=2 ** 40)
    read = ObservationBatch.from_reply(reply, 2 ** 40, len(observations))
    want = ObservationBatch.from_observations(observations)
    for name in ObservationBatch.__slots__:
        got, expected = getattr(read, name), getattr(want, name)
        assert got.dtype == expected.dtype and np.array_equal(got, expected), name
    # Whatever is not every item's Observation is declined, for pong_pb2 to report.
    assert ObservationBatch.from_reply(reply, 2 ** 40 + 1, len(observations)) is None
    assert ObservationBatch.from_reply(reply, 2 ** 40, len(observations) - 1) is None
    assert ObservationBatch.from_reply(batch_reply(observations[:1] + [None], 7), 7, 2) is None
    error = pong_pb2.Response(request_id=7)
    error.error.code = pong_pb2.ERROR_CODE_INVALID_ARGUMENT
    assert ObservationBatch.from_reply(error.SerializeToString(), 7, 0) is None
    for end in range(len(reply)):  # every truncation (pong_pb2 refuses each)
        assert ObservationBatch.from_reply(reply[:end], 2 ** 40, len(observations)) is None


@pytest.mark.parametrize("library", ["compiled", "numpy"])
def test_frame_sizes_that_do_not_fit_the_data_are_rejected(request, monkeypatch, library):
    if library == "numpy":
        monkeypatch.setattr(_native, "library", None)
    else:
        request.getfixturevalue("native")
    data = np.frombuffer(rows([1, 1, 2], [0]).data, dtype=np.uint8)
    assert row_runs_module.parse_row_runs(data, np.array([4]), 8, 2).y.tolist() == [0]
    for sizes in ([5], [3], [], [-1, 5]):
        with pytest.raises(ValueError, match="frame_sizes must be"):
            row_runs_module.parse_row_runs(data, np.array(sizes, dtype=np.int64), 8, 2)
        with pytest.raises(ValueError, match="frame_sizes must be"):
            row_runs_module.paint_row_runs(data, np.array(sizes, dtype=np.int64), 8, 2)


def test_without_the_compiled_decoder_the_package_falls_back_to_numpy(tmp_path):
    # The package's sources alone (as copied from client/python without a build): the missing
    # library is reported in _native.reason and ROW_RUNS frames still decode.
    shutil.copytree(os.path.dirname(pong_client.__file__), tmp_path / "pong_client",
                    ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    script = ("import numpy, pong_client\n"
              "from pong_client import _native\n"
              "from pong.v1 import pong_pb2\n"
              "assert _native.library is None\n"
              "print(_native.reason)\n"
              "frame = pong_pb2.Frame(width=8, height=2, data=bytes([1, 1, 2, 1, 0, 8]),\n"
              "                       encoding=pong_pb2.FRAME_ENCODING_ROW_RUNS)\n"
              "print(pong_client.decode_frame(frame).tolist())\n")
    env = {name: value for name, value in os.environ.items() if name != _native.ENVIRONMENT}
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            env=env, timeout=60, check=False)
    assert result.returncode == 0, result.stderr
    reason, pixels = result.stdout.splitlines()
    assert "libpong_client_native.so" in reason
    assert pixels == str([[0, 1, 1, 0, 0, 0, 0, 0], [1] * 8])
