"""Decoding of pong.v1 frames into numpy arrays.

decode_frame decodes one Frame; decode_frames decodes many frames of one size and encoding
into one (count, height, width) array with a fixed number of numpy calls for the whole batch;
decode_batch does the same for the frames of an ObservationBatch (observation_batch.py), the
vector environment's path. No decoder runs a Python loop per pixel or run, decode_batch none
per frame; ROW_RUNS frames are read, and PACKED_BITS frames unpacked, by the compiled decoder
when it is loaded (_native.py), else by numpy (ROW_RUNS with one step per row index for all
the frames at once, row_runs.py).

Each also decodes to the PACKED_BITS layout instead (packed=True): (count, ceil(height * width
/ 8)) uint8, each frame's pixels row-major, most significant bit first, as numpy.packbits packs
them; from PACKED_BITS frames that is a copy of the wire bytes, with no unpacking. decode_runs
and decode_batch_runs give the frames' row runs instead (a RowRuns, row_runs.py): from ROW_RUNS
frames the runs as sent, with no pixel painted.

A frame that does not decode raises FrameError (a PongError and a ValueError) saying what is
wrong: a data size that does not match the size and encoding, or malformed ROW_RUNS data (a
varint longer than 5 bytes, a zero-length run, a run that ends past the width, data that ends
inside a row, bytes after the last row).
"""

import numpy as np

from pong.v1 import pong_pb2

from . import _native
from .errors import FrameError
from .row_runs import RowRuns, packed_size, paint_row_runs, parse_row_runs, target_array

# The largest side of a frame the client decodes, as the C++ client: a larger one is a broken
# or hostile server, not a world.
MAX_SIDE = 16384

_PACKED = pong_pb2.FRAME_ENCODING_PACKED_BITS
_BYTES = pong_pb2.FRAME_ENCODING_BYTES
_ROW_RUNS = pong_pb2.FRAME_ENCODING_ROW_RUNS


def decode_frame(frame, packed=False):
    """Returns a pong.v1.Frame as a new numpy uint8 array of shape (height, width) of 0/1, or
    with packed=True of shape (packed_size(height, width),) in the PACKED_BITS layout.

    PACKED_BITS (the default; also FRAME_ENCODING_UNSPECIFIED) is unpacked most significant
    bit first, row-major, exactly as numpy.packbits would have packed it; BYTES is copied;
    ROW_RUNS is painted from its runs. Raises FrameError when the data does not decode.
    """
    return decode_frames((frame,), packed=packed)[0]


def decode_frames(frames, out=None, packed=False):
    """Decodes a non-empty sequence of pong.v1.Frame of one size and encoding into a numpy
    uint8 array of shape (len(frames), height, width) of 0/1, frame i at index i, or with
    packed=True (len(frames), packed_size(height, width)) in the PACKED_BITS layout, and
    returns it: `out` when given (a C-contiguous uint8 array of that shape, overwritten),
    else a new array.

    Raises FrameError naming the first frame that does not decode, or the first whose size
    or encoding differs from frame 0's; `out` may then hold partial data.
    """
    return _decode(*_frame_datas(frames), out, packed)


def decode_runs(frames):
    """The RowRuns (row_runs.py) of a non-empty sequence of pong.v1.Frame of one size and
    encoding: ROW_RUNS frames read as they are, the others decoded and their runs found.
    Raises FrameError as decode_frames."""
    return _runs(*_frame_datas(frames))


def decode_batch(batch, out=None, packed=False):
    """decode_frames for the frames of a non-empty ObservationBatch (observation_batch.py),
    with no Python step per frame. Without `out`, PACKED_BITS frames decoded packed=True are
    a view of batch.data when it is writable (a batch the compiled reader read), not a
    copy."""
    return _decode(*_batch_datas(batch), out, packed)


def decode_batch_runs(batch):
    """decode_runs for the frames of a non-empty ObservationBatch."""
    return _runs(*_batch_datas(batch))


def _frame_datas(frames):
    """(data, sizes, width, height, encoding) of a sequence of frames of one size and
    encoding: their data back to back (a uint8 array) and their sizes (int64); FrameError
    naming the first that differs from frame 0."""
    if not frames:
        raise ValueError("decoding needs at least one frame")
    first = frames[0]
    width, height = first.width, first.height
    encoding = _canonical(first.encoding)
    _check_size(width, height)
    datas = []
    for index, frame in enumerate(frames):
        if (frame.width != width or frame.height != height
                or _canonical(frame.encoding) != encoding):
            raise FrameError("bad frame: frame %d of %d is %d x %d %s, frame 0 is %d x %d %s"
                             % (index, len(frames), frame.width, frame.height,
                                _encoding_name(frame.encoding), width, height,
                                _encoding_name(encoding)))
        datas.append(frame.data)
    return (np.frombuffer(b"".join(datas), dtype=np.uint8),
            np.array([len(data) for data in datas], dtype=np.int64), width, height, encoding)


def _batch_datas(batch):
    """_frame_datas for the frames of an ObservationBatch, with no Python step per frame."""
    count = len(batch)
    if not count:
        raise ValueError("decoding needs at least one frame")
    width, height = int(batch.width[0]), int(batch.height[0])
    encodings = batch.encoding.copy()
    encodings[encodings == pong_pb2.FRAME_ENCODING_UNSPECIFIED] = _PACKED
    encoding = int(encodings[0])
    _check_size(width, height)
    differs = np.flatnonzero((batch.width != width) | (batch.height != height)
                             | (encodings != encoding))
    if differs.size:
        index = int(differs[0])
        raise FrameError("bad frame: frame %d of %d is %d x %d %s, frame 0 is %d x %d %s"
                         % (index, count, batch.width[index], batch.height[index],
                            _encoding_name(int(batch.encoding[index])), width, height,
                            _encoding_name(encoding)))
    return batch.data, batch.data_size, width, height, encoding


def _runs(data, sizes, width, height, encoding):
    """The RowRuns of the frames in `data`, as _decode takes them."""
    if encoding == _ROW_RUNS:
        return parse_row_runs(data, sizes, width, height)
    if encoding == _PACKED:
        return RowRuns.from_packed(_rows(data, sizes, packed_size(height, width), width,
                                         height, "PACKED_BITS"), height, width)
    return RowRuns.from_pixels(_decode(data, sizes, width, height, encoding, None, False))


def _check_size(width, height):
    if not 0 < width <= MAX_SIDE or not 0 < height <= MAX_SIDE:
        raise FrameError("bad frame: %d x %d is not a frame size (each side 1..%d)"
                         % (width, height, MAX_SIDE))


def _decode(data, sizes, width, height, encoding, out, packed):
    """Decodes the frames in `data` (a uint8 array of frames of one size and encoding back to
    back; sizes their sizes as an int64 array) into `out` or a new array, as
    decode_frames."""
    count = sizes.size
    pixels = width * height
    if encoding == pong_pb2.FRAME_ENCODING_ROW_DELTA:
        raise FrameError("bad frame: FRAME_ENCODING_ROW_DELTA holds only the rows changed since "
                         "the world's previous frame, which this decoder does not keep: take "
                         "the world's frames with PongEnv or PongVectorEnv, which keep it, or "
                         "create the world with FRAME_ENCODING_ROW_RUNS")
    if encoding not in (_PACKED, _BYTES, _ROW_RUNS):
        raise FrameError("bad frame: unknown encoding %d" % encoding)
    shape = (count, packed_size(height, width)) if packed else (count, height, width)
    if out is not None:
        target_array(out, shape)  # a bad `out` is refused before any frame is read
    if encoding == _ROW_RUNS:
        return paint_row_runs(data, sizes, width, height, out, packed)
    if encoding == _PACKED:
        # Packed to packed: the wire bytes as they are (or copied into `out`), nothing unpacked.
        rows = _rows(data, sizes, packed_size(height, width), width, height, "PACKED_BITS")
        if packed:
            decoded = rows
        elif _native.library is not None:
            decoded = target_array(out, shape)
            _native.library.PongPackedPixels(np.ascontiguousarray(rows).ctypes.data, count,
                                             width, height, decoded.ctypes.data)
            return decoded
        elif pixels % 8 == 0:
            decoded = np.unpackbits(rows.reshape(-1)).reshape(shape)
        else:
            decoded = np.unpackbits(rows, axis=1, count=pixels).reshape(shape)
    else:
        rows = _rows(data, sizes, pixels, width, height, "BYTES")
        decoded = np.packbits(rows, axis=1) if packed else rows.reshape(shape)
    if out is None:
        # A view of read-only wire bytes is copied, for an array the caller may write; a view
        # of a batch's own writable data (ObservationBatch.from_reply's) is returned as it is.
        return decoded if decoded.flags.writeable else decoded.copy()
    out[:] = decoded
    return out


def _rows(data, sizes, size, width, height, name):
    """The frames in `data` as a (count, size) uint8 view of it, when each is `size`
    bytes."""
    bad = np.flatnonzero(sizes != size)
    if bad.size:
        index = int(bad[0])
        raise FrameError("bad frame%s: %d x %d %s needs %d bytes, got %d"
                         % (_which(index, sizes.size), width, height, name, size,
                            sizes[index]))
    return data.reshape(sizes.size, size)


def _canonical(encoding):
    return _PACKED if encoding == pong_pb2.FRAME_ENCODING_UNSPECIFIED else encoding


def _encoding_name(encoding):
    try:
        return pong_pb2.FrameEncoding.Name(encoding)[len("FRAME_ENCODING_"):]
    except ValueError:
        return "encoding %d" % encoding


def _which(index, count):
    return "" if count == 1 else " %d of %d" % (index, count)
