"""Row runs: frames as the horizontal runs of their lit pixels, and the ROW_RUNS wire format.

A RowRuns holds the runs of a batch of frames as flat arrays, frame by frame, each frame's
row by row, each row's left to right: run j lights pixels x[j] .. x[j] + length[j] - 1 of row
y[j] of frame f, where offsets[f] <= j < offsets[f + 1]. It is what obs_type="runs" returns
(obs_type.py), what the ROW_RUNS encoding carries, and it paints itself into pixels or the
PACKED_BITS layout.

parse_row_runs reads the ROW_RUNS data of many frames (per row: a varint run count, then per
run a varint skip from the previous run's end and a varint length) into a RowRuns, and
paint_row_runs straight into pixels or PACKED_BITS. Both use the compiled decoder when it is
loaded (_native.py: one call checks the batch, one writes it) and numpy calls for the whole
batch otherwise (no Python step per frame or run, and for large batches one per row index);
the two give the same arrays and the same FrameError for every input.
"""

import numpy as np

from . import _native
from .errors import FrameError


def packed_size(height, width):
    """Bytes of one frame in the PACKED_BITS layout: ceil(height * width / 8)."""
    return (height * width + 7) // 8


def target_array(out, shape):
    """`out`, checked to be a C-contiguous uint8 array of `shape` (ValueError otherwise), or a
    new such array when `out` is None: where a decoder writes."""
    if out is None:
        return np.empty(shape, dtype=np.uint8)
    if out.shape != shape or out.dtype != np.uint8 or not out.flags.c_contiguous:
        raise ValueError("out must be a C-contiguous uint8 array of shape %s, got %s %s"
                         % (shape, out.dtype, out.shape))
    return out


class RowRuns:
    """The runs of `count` frames of height x width (see the module's docstring).

    Attributes: height, width; offsets (count + 1,) int64; y, x, length (runs,) int64.
    len() is the number of frames; runs[i] is frame i's RowRuns (one frame, its own arrays).
    """

    __slots__ = ("height", "width", "offsets", "y", "x", "length")

    def __init__(self, height, width, offsets, y, x, length):
        self.height, self.width = height, width
        self.offsets, self.y, self.x, self.length = offsets, y, x, length

    def __len__(self):
        return self.offsets.size - 1

    def __getitem__(self, index):
        count = len(self)
        if not -count <= index < count:
            raise IndexError("frame %d of %d" % (index, count))
        begin, end = self.offsets[index % count], self.offsets[index % count + 1]
        return RowRuns(self.height, self.width, np.array([0, end - begin]),
                       self.y[begin:end].copy(), self.x[begin:end].copy(),
                       self.length[begin:end].copy())

    def __eq__(self, other):
        return (isinstance(other, RowRuns) and (self.height, self.width)
                == (other.height, other.width)
                and all(np.array_equal(getattr(self, name), getattr(other, name))
                        for name in ("offsets", "y", "x", "length")))

    def __repr__(self):
        return "RowRuns(%d frames of %d x %d, %d runs)" % (len(self), self.width, self.height,
                                                          self.y.size)

    @classmethod
    def from_pixels(cls, pixels):
        """The maximal runs of the nonzero pixels of a (count, height, width) array, or of a
        (height, width) one as one frame."""
        pixels = np.asarray(pixels)
        if pixels.ndim == 2:
            pixels = pixels[np.newaxis]
        count, height, width = pixels.shape
        return cls._of_lit(np.flatnonzero(pixels), count, height, width)

    @classmethod
    def from_packed(cls, packed, height, width):
        """The maximal runs of frames of height x width in the PACKED_BITS layout, a (count,
        ceil(height * width / 8)) uint8 array (its padding bits ignored): by the compiled
        decoder when it is loaded (_native.py), else only its nonzero bytes are unpacked."""
        count, size = packed.shape
        pixels = height * width
        if size != packed_size(height, width):
            raise ValueError("packed frames of %d x %d take %d bytes each, got %d"
                             % (width, height, packed_size(height, width), size))
        if _native.library is not None:
            return cls._of_packed_native(np.ascontiguousarray(packed, dtype=np.uint8), height,
                                         width)
        lit_bytes = _nonzero_bytes(packed.reshape(-1))
        bits = np.unpackbits(packed.reshape(-1)[lit_bytes]).reshape(-1, 8)
        frame, byte = np.divmod(lit_bytes, size)
        pixel = (byte * 8)[:, np.newaxis] + np.arange(8)
        lit = (frame * pixels)[:, np.newaxis] + pixel
        return cls._of_lit(lit[(bits != 0) & (pixel < pixels)], count, height, width)

    @classmethod
    def _of_packed_native(cls, packed, height, width):
        count = packed.shape[0]
        offsets = np.empty(count + 1, dtype=np.int64)
        _native.library.PongPackedRunsCount(packed.ctypes.data, count, width, height,
                                            offsets.ctypes.data)
        y, x, length = (np.empty(int(offsets[-1]), dtype=np.int64) for _ in range(3))
        _native.library.PongPackedRuns(packed.ctypes.data, count, width, height, y.ctypes.data,
                                       x.ctypes.data, length.ctypes.data)
        return cls(height, width, offsets, y, x, length)

    @classmethod
    def _of_lit(cls, lit, count, height, width):
        """The maximal runs of the lit pixels `lit` (increasing flat indices into count x
        height x width): a run begins where a pixel does not follow the previous one or
        begins a row."""
        begins_run = np.ones(lit.size, dtype=bool)
        begins_run[1:] = (lit[1:] != lit[:-1] + 1) | (lit[1:] % width == 0)
        first = np.flatnonzero(begins_run)
        length = np.diff(np.append(first, lit.size))
        frame, in_frame = np.divmod(lit[first], height * width)
        y, x = np.divmod(in_frame, width)
        offsets = np.zeros(count + 1, dtype=np.int64)
        np.cumsum(np.bincount(frame, minlength=count), out=offsets[1:])
        return cls(height, width, offsets, y, x, length)

    def pixels(self, out=None):
        """The frames as a (count, height, width) uint8 array of 0/1: `out` when given (a
        C-contiguous uint8 array of that shape, overwritten), else a new array."""
        shape = (len(self), self.height, self.width)
        out = target_array(out, shape)
        out.fill(0)
        frame = np.repeat(np.arange(len(self)), np.diff(self.offsets))
        _paint_pixels((frame * self.height + self.y) * self.width + self.x, self.length,
                      out.reshape(-1))
        return out

    def packed(self, out=None):
        """The frames in the PACKED_BITS layout, (count, ceil(height * width / 8)) uint8,
        into `out` when given, else a new array (as pixels())."""
        out = target_array(out, (len(self), packed_size(self.height, self.width)))
        frame = np.repeat(np.arange(len(self)), np.diff(self.offsets))
        _paint_bits(frame * (8 * out.shape[1]) + self.y * self.width + self.x, self.length,
                    out)
        return out


def _nonzero_bytes(flat):
    """np.flatnonzero(flat) for a contiguous uint8 array, scanning it 8 bytes at a time."""
    whole = flat.size // 8 * 8
    words = np.flatnonzero(flat[:whole].view(np.uint64))
    candidates = np.concatenate(((words[:, np.newaxis] * 8 + np.arange(8)).reshape(-1),
                                 np.arange(whole, flat.size)))
    return candidates[flat[candidates] != 0]


def _paint_pixels(first, length, out):
    """Sets to 1 the pixels first[j] .. first[j] + length[j] - 1 of the flat `out` for every
    run j (runs in increasing order, not overlapping): one index per lit pixel, built by one
    cumulative sum of ones with each run's jump from the previous run's last pixel."""
    if not length.size:
        return
    index = np.int32 if out.size < 2 ** 31 else np.int64
    step = np.ones(int(length.sum()), dtype=index)
    run_begin = np.cumsum(length) - length
    jumps = first.astype(index)
    jumps[1:] -= (first[:-1] + length[:-1] - 1).astype(index)
    step[run_begin] = jumps
    out[np.cumsum(step, out=step)] = 1


def _paint_bits(first, length, out):
    """Sets the bits first[j] .. first[j] + length[j] - 1 of `out` (uint8, zeroed here, bits
    counted most significant first, as numpy.packbits) for every run j (in increasing order,
    not overlapping): the bytes a run covers whole are set to 0xFF, and the masks of the
    partly covered bytes, of which neighbouring runs may share one, are OR-ed per byte."""
    flat = out.reshape(-1)
    flat.fill(0)
    if not length.size:
        return
    end = first + length
    whole_begin = (first + 7) >> 3
    whole_end = end >> 3
    whole = np.maximum(whole_end - whole_begin, 0)
    if whole.any():
        run_begin = np.cumsum(whole) - whole
        index = np.arange(int(whole.sum())) + np.repeat(whole_begin - run_begin, whole)
        flat[index] = 0xFF
    # A run's partial bytes: its first byte when it starts mid-byte, its last when it ends
    # mid-byte (only the first when the run lies inside one byte), as masks of the bits
    # [lo, hi) of the byte. Run j's bytes come before run j + 1's, so (head, tail) pairs in run
    # order are sorted by byte, and the runs sharing a byte are neighbours.
    head = first >> 3
    head_hi = np.minimum(end - (head << 3), 8)
    byte = np.stack((head, whole_end), axis=1).reshape(-1)
    lo = np.stack((first & 7, np.zeros_like(first)), axis=1).reshape(-1)
    hi = np.stack((head_hi, end & 7), axis=1).reshape(-1)
    keep = lo < hi
    keep[0::2] &= (first & 7 != 0) | (head_hi < 8)
    keep[1::2] &= whole_end != head
    byte = byte[keep]
    masks = ((0xFF >> lo[keep]) & ~(0xFF >> hi[keep])).astype(np.uint8)
    if not byte.size:
        return
    starts = np.flatnonzero(np.concatenate(([True], byte[1:] != byte[:-1])))
    flat[byte[starts]] = np.bitwise_or.reduceat(masks, starts)


def parse_row_runs(data, frame_sizes, width, height):
    """The RowRuns of the ROW_RUNS frames in `data` (1-D uint8, frame i's frame_sizes[i]
    bytes after frame i - 1's; frame_sizes an int64 array); raises FrameError for malformed
    data (naming the frame when there are several), ValueError when frame_sizes are not
    sizes of `data`."""
    _check_sizes(data, frame_sizes)
    if _native.library is None:
        return _parse_numpy(data, frame_sizes, width, height)
    data, sizes, offsets = _native_check(data, frame_sizes, width, height)
    y, x, length = (np.empty(int(offsets[-1]), dtype=np.int64) for _ in range(3))
    _native.library.PongRowRunsRuns(data.ctypes.data, sizes.size, height, y.ctypes.data,
                                    x.ctypes.data, length.ctypes.data)
    return RowRuns(height, width, offsets, y, x, length)


def paint_row_runs(data, frame_sizes, width, height, out=None, packed=False):
    """The ROW_RUNS frames in `data` (as parse_row_runs takes them) as RowRuns.pixels(out) or
    with packed=True as RowRuns.packed(out) would paint them, with no RowRuns built when the
    compiled decoder is loaded; raises FrameError and ValueError as parse_row_runs."""
    _check_sizes(data, frame_sizes)
    if _native.library is None:
        runs = _parse_numpy(data, frame_sizes, width, height)
        return runs.packed(out) if packed else runs.pixels(out)
    data, sizes, _ = _native_check(data, frame_sizes, width, height)
    shape = (sizes.size, packed_size(height, width)) if packed else (sizes.size, height, width)
    out = target_array(out, shape)
    writer = _native.library.PongRowRunsPacked if packed else _native.library.PongRowRunsPixels
    writer(data.ctypes.data, sizes.size, width, height, out.ctypes.data)
    return out


def _check_sizes(data, frame_sizes):
    """A caller's error, not a frame's: the compiled decoder reads frame_sizes' bytes."""
    if not frame_sizes.size or frame_sizes.min() < 0 or frame_sizes.sum() != data.size:
        raise ValueError("frame_sizes must be one or more sizes >= 0 that add up to the data's "
                         "%d bytes, got %s" % (data.size, frame_sizes.tolist()))


def _native_check(data, frame_sizes, width, height):
    """(data, sizes, offsets): the batch as the compiled decoder reads it and its run offsets;
    FrameError with the numpy parser's text when a frame is malformed."""
    data = np.ascontiguousarray(data, dtype=np.uint8)
    sizes = np.ascontiguousarray(frame_sizes, dtype=np.int64)
    offsets = np.empty(sizes.size + 1, dtype=np.int64)
    error = _native.Error()
    if _native.library.PongRowRunsCheck(data.ctypes.data, sizes.ctypes.data, sizes.size, width,
                                        height, offsets.ctypes.data, error):
        raise _native_error(error, sizes.size, width, height)
    return data, sizes, offsets


def _native_error(error, count, width, height):
    what = "%d x %d ROW_RUNS" % (width, height)
    fault = error.fault
    if fault == _native.TOO_SHORT:
        text = ("%s data is truncated: %d bytes for %d rows (every row takes at least 1 byte)"
                % (what, error.size, height))
    elif fault == _native.VARINT_TRUNCATED:
        text = "%s data is truncated inside a varint" % what
    elif fault == _native.VARINT_TOO_LONG:
        text = "%s data holds a varint longer than 5 bytes" % what
    elif fault == _native.ENDS_INSIDE_ROW:
        text = "%s data is truncated: it ends inside row %d" % (what, error.row)
    elif fault == _native.TRAILING_BYTES:
        text = "%s data has bytes after the last row" % what
    elif fault == _native.ZERO_LENGTH:
        text = "%s run %d of row %d has length 0" % (what, error.run, error.row)
    else:
        text = ("%s run %d of row %d ends at x = %d, past the width"
                % (what, error.run, error.row, error.x))
    where = "" if count == 1 else " %d of %d" % (error.frame, count)
    return FrameError("bad frame%s: %s" % (where, text))


def _parse_numpy(data, frame_sizes, width, height):
    """parse_row_runs by numpy calls for the whole batch.

    The frames' varints are parsed together; the value index of each row's run count is found
    from each frame's first value (row r + 1 starts 1 + 2 * n_r values after row r) for all
    the frames at once (_row_starts); the data is accepted only when each frame's last row
    ends exactly where the next frame (or the data) ends.
    """
    try:
        return _parse(data, frame_sizes, width, height)
    except FrameError:
        if frame_sizes.size == 1:
            raise
        _raise_first_bad_frame(data, frame_sizes, width, height)
        raise


def _raise_first_bad_frame(data, sizes, width, height):
    """Parses each frame alone and raises the first one's FrameError, naming the frame."""
    for index, (begin, size) in enumerate(zip((np.cumsum(sizes) - sizes).tolist(),
                                              sizes.tolist())):
        try:
            _parse(data[begin:begin + size], sizes[index:index + 1], width, height)
        except FrameError as error:
            raise FrameError("bad frame %d of %d: %s"
                             % (index, sizes.size, str(error)[len("bad frame: "):])) from None


def _parse(data, frame_sizes, width, height):
    count = frame_sizes.size
    what = "%d x %d ROW_RUNS" % (width, height)
    if data.size < count * height:
        raise FrameError("bad frame: %s data is truncated: %d bytes for %d rows (every row "
                         "takes at least 1 byte)" % (what, data.size, count * height))
    values, ends_before = _varints(data, what)
    m = values.size
    # next_row[v]: the value index of the next row's count if a row's count is value v; m + 1,
    # a sentinel that maps to itself, for a row that would end past the data (or start at its
    # end).
    next_row = np.empty(m + 2, dtype=np.int32)
    np.minimum(np.arange(1, m + 1, dtype=np.int32) + 2 * values, m + 1, out=next_row[:m])
    next_row[m:] = m + 1
    # Each frame's first value: a frame must begin where a varint begins.
    frame_bytes = np.cumsum(frame_sizes) - frame_sizes
    frame_begin = ends_before[frame_bytes]
    if count > 1 and not (ends_before[frame_bytes[1:] - 1] < frame_begin[1:]).all():
        raise FrameError("bad frame: %s data does not split into frames" % what)
    frame_end = np.empty(count, dtype=np.int32)
    frame_end[:-1] = frame_begin[1:]
    frame_end[-1] = m
    starts = _row_starts(next_row, frame_begin, height)
    if not np.array_equal(next_row[starts[:, -1]], frame_end):
        last_start = int(starts[-1, -1])
        if last_start >= m or last_start + 1 + 2 * int(values[last_start]) > m:
            raise FrameError("bad frame: %s data is truncated: it ends inside row %d"
                             % (what, _first_truncated_row(starts[-1], values, m)))
        if count == 1:
            raise FrameError("bad frame: %s data has bytes after the last row" % what)
        raise FrameError("bad frame: %s data does not split into frames" % what)

    # Every value that is not a row count is a run's skip or length, in order.
    starts = starts.reshape(-1)
    is_count = np.zeros(m, dtype=bool)
    is_count[starts] = True
    pairs = values[~is_count]
    skips, lengths = pairs[0::2], pairs[1::2]
    counts = values[starts]
    run_row = np.repeat(np.arange(count * height, dtype=np.int32), counts)
    if not lengths.all():
        bad = int(np.flatnonzero(lengths == 0)[0])
        raise FrameError("bad frame: %s run %d of row %d has length 0"
                         % (what, bad - _first_run(counts)[run_row[bad]], run_row[bad] % height))
    # Each run's end: the running sum of skips and lengths, less its sum before its row.
    advance = np.cumsum(skips + lengths, dtype=np.int64)
    before_row = np.concatenate(([0], advance))[_first_run(counts)]
    ends = advance - before_row[run_row]
    if lengths.size and ends.max() > width:
        bad = int(np.flatnonzero(ends > width)[0])
        raise FrameError("bad frame: %s run %d of row %d ends at x = %d, past the width"
                         % (what, bad - _first_run(counts)[run_row[bad]], run_row[bad] % height,
                            ends[bad]))
    offsets = np.zeros(count + 1, dtype=np.int64)
    np.cumsum(counts.reshape(count, height).sum(axis=1), out=offsets[1:])
    return RowRuns(height, width, offsets, (run_row % height).astype(np.int64),
                   ends - lengths, lengths.astype(np.int64))


def _row_starts(next_row, frame_begin, height):
    """The value index of each row's count, (frames, height) int32: row r + 1 of each frame
    from its row r, next_row[v] being the next row's when a row starts at v.

    Few values per row (small batches): by pointer doubling, round k appending each frame's
    next 2^k rows with next_row applied 2^k times (log2(height) gathers over all the values);
    else row by row, one small gather per row index for all the frames at once.
    """
    if next_row.size < 100 * height:
        starts = frame_begin[:, np.newaxis]
        jump = next_row
        while starts.shape[1] < height:
            starts = np.concatenate((starts, jump[starts]), axis=1)
            if starts.shape[1] < height:
                jump = jump[jump]
        return starts[:, :height]
    starts = np.empty((height, frame_begin.size), dtype=np.int32)
    row = frame_begin
    for r in range(height):
        starts[r] = row
        row = next_row[row]
    return starts.T.copy()


def _varints(data, what):
    """(values, ends_before): the varints of `data` as int32 (values above 2^29, which no
    frame holds, read as 2^29, so that row ends stay within int32) and, for each byte, how
    many varints end before it."""
    continued = data >= 0x80
    if continued[-1]:
        raise FrameError("bad frame: %s data is truncated inside a varint" % what)
    ends = ~continued
    ends_before = np.empty(data.size + 1, dtype=np.int32)
    ends_before[0] = 0
    np.cumsum(ends, out=ends_before[1:])
    two = continued[:-1]  # byte i + 1 ends a varint of two or more bytes
    if not (two & continued[1:]).any():  # every value below 16,384, as in any frame that wide
        full = data.astype(np.int32)
        full[1:][two] = full[1:][two] << 7 | data[:-1][two] & 0x7F
        return full[ends], ends_before
    last = np.flatnonzero(ends)
    begins = np.concatenate(([0], last[:-1] + 1))
    sizes = last - begins + 1
    if sizes.max() > 5:
        raise FrameError("bad frame: %s data holds a varint longer than 5 bytes" % what)
    shifts = 7 * (np.arange(data.size) - np.repeat(begins, sizes))
    values = np.add.reduceat((data & 0x7F).astype(np.int64) << shifts, begins)
    return np.minimum(values, 2 ** 29).astype(np.int32), ends_before


def _first_run(counts):
    return np.cumsum(counts) - counts


def _first_truncated_row(starts, values, m):
    ends = np.where(starts < m, starts + 1 + 2 * values[np.minimum(starts, m - 1)], m + 1)
    return int(np.flatnonzero(ends > m)[0])
