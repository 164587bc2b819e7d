"""Decoding of pong.v1 frames into numpy arrays.

decode_frame decodes one Frame; decode_frames decodes many frames of one size and encoding
into one (count, height, width) array with a fixed number of numpy calls for the whole batch;
decode_batch does the same for the frames of an ObservationBatch (observation_batch.py), the
vector environment's path. No decoder runs a Python loop per pixel, run or row, and
decode_batch none per frame.

Each also decodes to the PACKED_BITS layout instead (packed=True): (count, ceil(height * width
/ 8)) uint8, each frame's pixels row-major, most significant bit first, as numpy.packbits packs
them; from PACKED_BITS frames that is a copy of the wire bytes, with no unpacking.

A frame that does not decode raises FrameError (a PongError and a ValueError) saying what is
wrong: a data size that does not match the size and encoding, or malformed ROW_RUNS data (a
varint longer than 5 bytes, a zero-length run, a run that ends past the width, data that ends
inside a row, bytes after the last row).
"""

import numpy as np

from pong.v1 import pong_pb2

from .errors import FrameError

# The largest side of a frame the client decodes, as the C++ client: a larger one is a broken
# or hostile server, not a world.
MAX_SIDE = 16384

_PACKED = pong_pb2.FRAME_ENCODING_PACKED_BITS
_BYTES = pong_pb2.FRAME_ENCODING_BYTES
_ROW_RUNS = pong_pb2.FRAME_ENCODING_ROW_RUNS


def packed_size(height, width):
    """Bytes of one frame in the PACKED_BITS layout: ceil(height * width / 8)."""
    return (height * width + 7) // 8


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
    if not frames:
        raise ValueError("decode_frames needs at least one frame")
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
    return _decode(datas, np.array([len(data) for data in datas], dtype=np.int64), width,
                   height, encoding, out, packed)


def decode_batch(batch, out=None, packed=False):
    """decode_frames for the frames of a non-empty ObservationBatch (observation_batch.py),
    with no Python step per frame."""
    count = len(batch)
    if not count:
        raise ValueError("decode_batch needs at least one frame")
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
    return _decode(batch.datas, batch.data_size, width, height, encoding, out, packed)


def _check_size(width, height):
    if not 0 < width <= MAX_SIDE or not 0 < height <= MAX_SIDE:
        raise FrameError("bad frame: %d x %d is not a frame size (each side 1..%d)"
                         % (width, height, MAX_SIDE))


def _decode(datas, sizes, width, height, encoding, out, packed):
    """Decodes the frames `datas` (bytes each, of one size and encoding; sizes their sizes as
    an int64 array) into `out` or a new array, as decode_frames."""
    count = sizes.size
    pixels = width * height
    if encoding not in (_PACKED, _BYTES, _ROW_RUNS):
        raise FrameError("bad frame: unknown encoding %d" % encoding)
    shape = (count, packed_size(height, width)) if packed else (count, height, width)
    if out is not None and (out.shape != shape or out.dtype != np.uint8
                            or not out.flags.c_contiguous):
        raise ValueError("out must be a C-contiguous uint8 array of shape %s, got %s %s"
                         % (shape, out.dtype, out.shape))
    if encoding == _ROW_RUNS:
        decoded = out if out is not None and not packed else np.empty(
            (count, height, width), dtype=np.uint8)
        decoded.fill(0)
        data = np.frombuffer(b"".join(datas), dtype=np.uint8)
        try:
            _paint_row_runs(data, sizes, width, height, decoded.reshape(-1))
        except FrameError:
            if count == 1:
                raise
            _raise_first_bad_row_runs(data, sizes, width, height)
            raise
        if packed:
            decoded = np.packbits(decoded.reshape(count, pixels), axis=1)
    elif encoding == _PACKED:
        # Packed to packed: the wire bytes copied straight into the result, nothing unpacked.
        rows = out if packed and out is not None else None
        rows = _rows(datas, sizes, packed_size(height, width), width, height, "PACKED_BITS",
                     rows)
        if packed:
            decoded = rows
        elif pixels % 8 == 0:
            decoded = np.unpackbits(rows.reshape(-1)).reshape(shape)
        else:
            decoded = np.unpackbits(rows, axis=1, count=pixels).reshape(shape)
    else:
        rows = out.reshape(count, pixels) if out is not None and not packed else None
        rows = _rows(datas, sizes, pixels, width, height, "BYTES", rows)
        decoded = np.packbits(rows, axis=1) if packed else rows.reshape(shape)
    if out is None or decoded is out or decoded.base is out:
        return decoded if out is None else out
    out[:] = decoded
    return out


def _rows(datas, sizes, size, width, height, name, rows=None):
    """The frames as a (count, size) uint8 array, when each is `size` bytes: written into
    `rows` when given, else into a new array, by one numpy assignment of all the bytes."""
    bad = np.flatnonzero(sizes != size)
    if bad.size:
        index = int(bad[0])
        raise FrameError("bad frame%s: %d x %d %s needs %d bytes, got %d"
                         % (_which(index, sizes.size), width, height, name, size,
                            sizes[index]))
    if rows is None:
        rows = np.empty((sizes.size, size), dtype=np.uint8)
    rows.view("S%d" % size).reshape(sizes.size)[:] = datas
    return rows


def _canonical(encoding):
    return _PACKED if encoding == pong_pb2.FRAME_ENCODING_UNSPECIFIED else encoding


def _encoding_name(encoding):
    try:
        return pong_pb2.FrameEncoding.Name(encoding)[len("FRAME_ENCODING_"):]
    except ValueError:
        return "encoding %d" % encoding


def _which(index, count):
    return "" if count == 1 else " %d of %d" % (index, count)


def _raise_first_bad_row_runs(data, sizes, width, height):
    """Decodes each frame alone and raises the first one's FrameError, naming the frame."""
    for index, (begin, size) in enumerate(zip((np.cumsum(sizes) - sizes).tolist(),
                                              sizes.tolist())):
        try:
            _paint_row_runs(data[begin:begin + size], sizes[index:index + 1], width, height,
                            np.zeros(width * height, dtype=np.uint8))
        except FrameError as error:
            raise FrameError("bad frame %d of %d: %s"
                             % (index, sizes.size, str(error)[len("bad frame: "):])) from None


def _paint_row_runs(data, frame_sizes, width, height, out):
    """Sets to 1 the pixels of `out` (count * height * width, zeros) that the ROW_RUNS frames
    in `data` (1-D uint8, frame i's frame_sizes[i] bytes after frame i - 1's) turn on; raises
    FrameError for malformed data.

    The frames are decoded as one stream of count * height rows: their varints are parsed
    together, the position of each row's run count is found by pointer doubling (row r + 1
    starts 1 + 2 * n_r values after row r), and the stream is accepted only when every frame's
    first row starts exactly at that frame's first byte and the last row ends at the end.
    """
    rows = frame_sizes.size * height
    what = "%d x %d ROW_RUNS" % (width, height)
    if data.size < rows:
        raise FrameError("bad frame: %s data is truncated: %d bytes for %d rows (every row "
                         "takes at least 1 byte)" % (what, data.size, rows))
    continued = data >= 0x80
    if continued[-1]:
        raise FrameError("bad frame: %s data is truncated inside a varint" % what)
    last = np.flatnonzero(~continued)
    begins = np.empty_like(last)
    begins[0] = 0
    begins[1:] = last[:-1] + 1
    sizes = last - begins + 1
    if sizes.max() > 5:
        raise FrameError("bad frame: %s data holds a varint longer than 5 bytes" % what)
    if sizes.max() <= 2:  # every value below 16,384, as in any frame up to that wide
        values = data[last].astype(np.int64)
        two = np.flatnonzero(sizes == 2)
        values[two] = values[two] << 7 | data[last[two] - 1] & 0x7F
    else:
        shifts = 7 * (np.arange(data.size) - np.repeat(begins, sizes))
        values = np.add.reduceat((data & 0x7F).astype(np.int64) << shifts, begins)

    # jump[v]: the value index of the next row's count if a row's count is value v. Clamped
    # to m, a sentinel that maps to itself, for a row that would end past the data; squared
    # each round, so that round k appends the next 2^k row starts.
    m = values.size
    jump = np.empty(m + 1, dtype=np.int64)
    np.minimum(np.arange(1, m + 1) + 2 * values, m, out=jump[:m])
    jump[m] = m
    starts = np.zeros(1, dtype=np.int64)
    while starts.size < rows:
        starts = np.concatenate((starts, jump[starts]))
        jump = jump[jump]
    starts = starts[:rows]
    last_row = int(starts[-1])
    if last_row >= m or last_row + 1 + 2 * int(values[last_row]) > m:
        raise FrameError("bad frame: %s data is truncated: it ends inside row %d"
                         % (what, _first_truncated_row(starts, values, m) % height))
    if last_row + 1 + 2 * int(values[last_row]) < m:
        raise FrameError("bad frame: %s data has bytes after the last row" % what)
    if frame_sizes.size > 1:
        if not np.array_equal(begins[starts[::height]], np.cumsum(frame_sizes) - frame_sizes):
            raise FrameError("bad frame: %s data does not split into frames" % what)

    counts = values[starts]
    total = int(counts.sum())
    if total == 0:
        return
    run_row = np.repeat(np.arange(rows), counts)
    first_run = np.cumsum(counts) - counts
    run_in_row = np.arange(total) - first_run[run_row]
    at = starts[run_row] + 1 + 2 * run_in_row
    skips = values[at]
    lengths = values[at + 1]
    if not lengths.all():
        bad = int(np.flatnonzero(lengths == 0)[0])
        raise FrameError("bad frame: %s run %d of row %d has length 0"
                         % (what, run_in_row[bad], run_row[bad] % height))
    advance = np.cumsum(skips + lengths)
    ends = advance - (advance - skips - lengths)[first_run[run_row]]
    if ends.max() > width:
        bad = int(np.flatnonzero(ends > width)[0])
        raise FrameError("bad frame: %s run %d of row %d ends at x = %d, past the width"
                         % (what, run_in_row[bad], run_row[bad] % height, ends[bad]))
    # One index per painted pixel: each run's first pixel repeated over the run, plus the
    # pixel's rank in the run. int32 where it fits: half the memory of the largest arrays.
    index = np.int32 if out.size < 2 ** 31 else np.int64
    painted = np.cumsum(lengths)
    first_pixel = (run_row * width + ends - painted).astype(index)
    pixels = np.repeat(first_pixel, lengths)
    pixels += np.arange(pixels.size, dtype=index)
    out[pixels] = 1


def _first_truncated_row(starts, values, m):
    ends = np.where(starts < m, starts + 1 + 2 * values[np.minimum(starts, m - 1)], m + 1)
    return int(np.flatnonzero(ends > m)[0])
