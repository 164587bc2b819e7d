"""FrameCache: the last frame of each FRAME_ENCODING_ROW_DELTA world of an environment.

A ROW_DELTA world's Step frame lists only the rows that changed since the world's previous
reply frame (docs/protocol.md, "Frames and encodings"); its Reset's frame, and a Step's with
Step.full_frame, is a ROW_RUNS key frame. Each frame carries a number, its base's being one
less. The cache holds each world's frame in the PACKED_BITS layout with its number, takes a
batch of the worlds' frames onto them (a key frame replaces a world's frame, a delta redraws
the rows it lists) and hands the result on as PACKED_BITS frames, so an environment's
observations are those of a PACKED_BITS world of the same seed and config, by the same
decoding.

A world whose frame is lost (a failed or unanswered request, a delta against another frame
than the one held, a frame that does not decode) holds nothing until a key frame comes: its
next Step asks one (full_frame). Every such loss raises a PongError naming the world, the
numbers and that the next step asks a full frame; no frame is ever drawn on a wrong base.

The environment, not the Client, holds the frames: the Client hands out each reply's frames
as the server sent them (decode_frame and the low-level API see the wire), and the
environment is where frames become observations and where a lost reply is known.
"""

import numpy as np

from pong.v1 import pong_pb2

from . import _native
from .errors import FrameError, PongError
from .observation_batch import ObservationBatch
from .row_runs import _native_error, packed_size, paint_row_runs

_ROW_RUNS = pong_pb2.FRAME_ENCODING_ROW_RUNS
_ROW_DELTA = pong_pb2.FRAME_ENCODING_ROW_DELTA
# PongRowDeltaKind (native/row_delta.h).
_SKIP, _KEY, _DELTA = 0, 1, 2
# The worlds an error names one by one; the rest are counted.
_NAMED = 4
_NEXT = "the next step asks a full frame"


class FrameCache:
    """The frames of `world_ids` (ROW_DELTA worlds of height x width), in that order; none is
    held at first. packed: held and handed on as PACKED_BITS frames (for "packed"
    observations, a copy of them), else as ROW_RUNS frames (for "pixels" and "runs", which
    ROW_RUNS frames give at the cost of ROW_RUNS; a delta splices its rows into the held
    frame's)."""

    def __init__(self, world_ids, height, width, packed=True):
        self.world_ids = np.array(world_ids, dtype=np.uint64)
        count = self.world_ids.size
        self.height, self.width = height, width
        self.packed = packed
        self.numbers = np.zeros(count, dtype=np.uint64)  # 0: none held
        if packed:
            self._frames = np.zeros((count, packed_size(height, width)), dtype=np.uint8)
            self._view = self._frames.reshape(-1).view()
            self._view.flags.writeable = False  # decoders copy it, never hand it out
            self._sizes = np.full(count, self._frames.shape[1], dtype=np.int64)
        else:
            self._data = np.zeros(0, dtype=np.uint8)  # each world's ROW_RUNS frame in turn
            self._sizes = np.zeros(count, dtype=np.int64)
        self._encoding = np.full(count, pong_pb2.FRAME_ENCODING_PACKED_BITS if packed
                                 else _ROW_RUNS, dtype=np.int64)

    def wants_full_frame(self):
        """A bool array: the worlds of which nothing is held, whose next Step asks
        full_frame."""
        return self.numbers == 0

    def packed_frame(self, index):
        """World `index`'s frame held, a new PACKED_BITS array (zeros when none is held)."""
        if self.packed:
            return self._frames[index].copy()
        if not self.numbers[index]:
            return np.zeros(packed_size(self.height, self.width), dtype=np.uint8)
        begin = int(self._sizes[:index].sum())
        return paint_row_runs(self._data[begin:begin + self._sizes[index]],
                              self._sizes[index:index + 1], self.width, self.height,
                              packed=True)[0]

    def lost(self, error):
        """Forgets every world's frame after `error` (a PongError: a request failed or went
        unanswered, so the frames it would have brought are unknown) and returns the error to
        raise: the same class, code and server message, its text saying what was lost."""
        held = self.numbers.copy()
        self.numbers[:] = 0
        worlds = _name_worlds(self.world_ids, held)
        lost = ("the frame of ROW_DELTA %s is lost: %s" % (worlds, _NEXT)
                if self.world_ids.size == 1 else
                "the frames of ROW_DELTA %s are lost: the next step asks each a full frame"
                % worlds)
        return type(error)("%s; %s" % (error, lost),
                           code=error.code, server_message=error.server_message,
                           endpoint=error.endpoint)

    def take(self, batch):
        """Takes `batch` (an ObservationBatch holding one frame of each world, in order) onto
        the frames held and returns the batch with those frames in place of the wire's,
        PACKED_BITS or ROW_RUNS (its data a read-only view of the cache: decode it before the
        next take).

        Raises FrameError naming the first world whose frame was not taken (a delta against
        another frame than the one held, or a frame that does not decode), its numbers and
        that its next step asks a full frame; the worlds whose frames were taken hold them,
        the others nothing."""
        if len(batch) != self.world_ids.size or not np.array_equal(batch.world_id,
                                                                   self.world_ids):
            raise PongError("a batch of worlds %s does not answer worlds %s"
                            % (batch.world_id.tolist(), self.world_ids.tolist()))
        number = batch.number
        held = self.numbers.copy()
        self.numbers[:] = 0  # until each frame is taken
        is_key = batch.encoding == _ROW_RUNS
        is_delta = batch.encoding == _ROW_DELTA
        good = ((is_key | (is_delta & (held == number - np.uint64(1)))) & (number != 0)
                & (batch.width == self.width) & (batch.height == self.height))
        kinds = (is_key * _KEY + is_delta * _DELTA).astype(np.int32)
        problems = {} if good.all() else self._problems(batch, held, is_key | is_delta)
        kinds[list(problems)] = _SKIP
        data = np.ascontiguousarray(batch.data, dtype=np.uint8)
        sizes = np.ascontiguousarray(batch.data_size, dtype=np.int64)
        if self.packed:
            faults = _take(data, sizes, kinds, self.width, self.height, self._frames)
        else:
            faults = self._splice(data, sizes, kinds)
        for index, text in faults.items():
            what = "key frame" if kinds[index] == _KEY else "FRAME_ENCODING_ROW_DELTA frame"
            problems[index] = "%s %d: %s" % (what, number[index], text)
        taken = kinds != _SKIP
        taken[list(faults)] = False
        self.numbers[taken] = number[taken]
        if problems:
            first = min(problems)
            more = len(problems) - 1
            raise FrameError("world %d: %s; %s%s"
                             % (self.world_ids[first], problems[first], _NEXT,
                                "" if not more else " (and %d more world%s: %s)"
                                % (more, "s" * (more > 1), _world_list(
                                    self.world_ids[sorted(problems)[1:]]))))
        return ObservationBatch(
            world_id=batch.world_id, reward=batch.reward, terminated=batch.terminated,
            truncated=batch.truncated, episode=batch.episode, step=batch.step,
            width=batch.width, height=batch.height, encoding=self._encoding,
            data=self._view if self.packed else self._data, data_size=self._sizes,
            number=number)

    def _problems(self, batch, held, known):
        """{index: what is wrong} of the frames that are not to be taken."""
        number = batch.number
        base = number - np.uint64(1)
        problems = {}
        for index in np.flatnonzero(~known).tolist():
            problems[index] = ("frame %d is %s, but a ROW_DELTA world sends ROW_RUNS key frames "
                               "and ROW_DELTA frames"
                               % (number[index], _encoding_name(batch.encoding[index])))
        for index in np.flatnonzero((batch.width != self.width)
                                    | (batch.height != self.height)).tolist():
            problems[index] = ("frame %d is %d x %d, the world's frames %d x %d"
                               % (number[index], batch.width[index], batch.height[index],
                                  self.width, self.height))
        for index in np.flatnonzero((batch.encoding == _ROW_DELTA) & (held != base)).tolist():
            problems[index] = (
                "frame %d is FRAME_ENCODING_ROW_DELTA against frame %d, but this environment "
                "holds %s" % (number[index], base[index],
                              "no frame of the world" if held[index] == 0
                              else "frame %d" % held[index]))
        for index in np.flatnonzero(number == 0).tolist():
            problems[index] = "a %s frame with no number (Frame.number 0)" % _encoding_name(
                batch.encoding[index])
        return problems

    def _splice(self, data, sizes, kinds):
        """Takes the frames onto the ROW_RUNS frames held (a new buffer); returns {index:
        what is wrong} of the frames not taken (their worlds' frames as they were)."""
        out = np.empty(self._data.size + data.size, dtype=np.uint8)
        out_sizes = np.empty_like(self._sizes)
        if _native.library is not None:
            faults = np.zeros(kinds.size, dtype=np.int32)
            error = _native.Error()
            bad = _native.library.PongRowDeltaSplice(
                data.ctypes.data, sizes.ctypes.data, kinds.ctypes.data, kinds.size, self.width,
                self.height, self._data.ctypes.data, self._sizes.ctypes.data, out.ctypes.data,
                out_sizes.ctypes.data, faults.ctypes.data, error)
            texts = {} if not bad else _texts(data, sizes, kinds, faults, error, self.width,
                                               self.height)
        else:
            texts = {}
            pieces = []
            begins = np.cumsum(sizes) - sizes
            held_begins = np.cumsum(self._sizes) - self._sizes
            for index, kind in enumerate(kinds.tolist()):
                held = self._data[held_begins[index]:held_begins[index] + self._sizes[index]]
                frame = data[begins[index]:begins[index] + sizes[index]]
                piece, text = _splice_one(frame, kind, self.width, self.height, held)
                if text is not None:
                    texts[index] = text
                pieces.append(held if piece is None else piece)
            out_sizes[:] = [piece.size for piece in pieces]
            out = np.concatenate(pieces) if pieces else out
        self._data = out[:int(out_sizes.sum())]
        self._data.flags.writeable = False
        self._sizes = out_sizes
        return texts


def _take(data, sizes, kinds, width, height, frames):
    """Takes frame i of `data` (sizes as ObservationBatch.data_size) of kind kinds[i] onto
    frames[i]; returns {index: what is wrong} of the frames not taken (their frames
    unchanged)."""
    if _native.library is not None:
        faults = np.zeros(kinds.size, dtype=np.int32)
        error = _native.Error()
        if not _native.library.PongRowDeltaTake(data.ctypes.data, sizes.ctypes.data,
                                                kinds.ctypes.data, kinds.size, width, height,
                                                frames.ctypes.data, faults.ctypes.data, error):
            return {}
        return _texts(data, sizes, kinds, faults, error, width, height)
    texts = {}
    begin = 0
    for index, (size, kind) in enumerate(zip(sizes.tolist(), kinds.tolist())):
        if kind != _SKIP:
            text = _take_one(data[begin:begin + size], kind, width, height, frames[index])
            if text is not None:
                texts[index] = text
        begin += size
    return texts


def _texts(data, sizes, kinds, faults, error, width, height):
    """{index: what is wrong} of the frames the compiled decoder refused (faults), the first
    from its `error`, the others found again by the numpy path (on a scratch frame)."""
    bad = np.flatnonzero(faults).tolist()
    texts = {bad[0]: _native_text(error, width, height, kinds[bad[0]])}
    begins = np.cumsum(sizes) - sizes
    scratch = np.zeros(packed_size(height, width), dtype=np.uint8)
    for index in bad[1:]:
        texts[index] = _take_one(data[begins[index]:begins[index] + sizes[index]],
                                 kinds[index], width, height, scratch)
    return texts


def _splice_one(data, kind, width, height, held):
    """(frame, what is wrong): ROW_RUNS `data` as it is, or ROW_DELTA `data`'s rows spliced
    into `held` (a ROW_RUNS frame), as a uint8 array; (None, text) when it does not decode,
    (None, None) for a skip."""
    if kind == _SKIP:
        return None, None
    if kind == _KEY:
        try:
            paint_row_runs(data, np.array([data.size], dtype=np.int64), width, height,
                           packed=True)
        except FrameError as error:
            return None, str(error)[len("bad frame: "):]
        return data, None
    rows = []
    text = _parse_delta(data.tolist(), width, height, rows)
    if text is not None:
        return None, "%d x %d ROW_DELTA %s" % (width, height, text)
    listed = {y: data[begin:end] for y, _, begin, end in rows}
    return np.concatenate([listed.get(y, row) for y, row in
                           enumerate(_held_rows(held, height))]), None


def _held_rows(held, height):
    """The rows of checked ROW_RUNS data `held`, each a uint8 array of its bytes."""
    values = held.tolist()
    at = 0
    rows = []

    def read():
        nonlocal at
        value = shift = 0
        while True:
            byte = values[at]
            at += 1
            value |= (byte & 0x7F) << shift
            shift += 7
            if byte < 0x80:
                return value
    for _ in range(height):
        begin = at
        for _ in range(2 * read()):
            read()
        rows.append(held[begin:at])
    return rows


def _take_one(data, kind, width, height, frame):
    """Takes one frame onto `frame` (a packed row of the cache); what is wrong, or None."""
    if kind == _KEY:
        try:
            frame[:] = paint_row_runs(data, np.array([data.size], dtype=np.int64), width,
                                      height, packed=True)[0]
        except FrameError as error:
            return str(error)[len("bad frame: "):]
        return None
    rows = []
    text = _parse_delta(data.tolist(), width, height, rows)
    if text is not None:
        return "%d x %d ROW_DELTA %s" % (width, height, text)
    if rows:
        pixels = np.unpackbits(frame, count=width * height).reshape(height, width)
        for y, runs, _, _ in rows:
            pixels[y] = 0
            for x, length in runs:
                pixels[y, x:x + length] = 1
        frame[:] = np.packbits(pixels.reshape(-1))
    return None


def _parse_delta(data, width, height, rows):
    """Appends (y, [(x, length), ...], begin, end) for each row the ROW_DELTA bytes `data` (a
    list of ints) list to `rows`, [begin, end) the row's bytes as ROW_RUNS writes a row; returns what is wrong with them (the text of the compiled decoder's
    fault, native/row_delta.cc, in the same byte order), or None."""
    at = 0
    size = len(data)

    def read():
        # (value, fault): as DeltaReader::Read, values above 2^29 read as 2^29.
        nonlocal at
        if at == size:
            return 0, _native.ENDS_INSIDE_ROW
        value = 0
        for shift in range(0, 35, 7):
            if at == size:
                return 0, _native.VARINT_TRUNCATED
            byte = data[at]
            at += 1
            value |= (byte & 0x7F) << shift
            if not byte & 0x80:
                return min(value, 2 ** 29), 0
        return 0, _native.VARINT_TOO_LONG

    following = 0  # the row a skip of 0 lists
    while at < size:
        skip, fault = read()
        if fault:
            return _fault_text(fault, following, 0, 0)
        y = following + skip
        if y >= height:
            return _fault_text(_native.PAST_HEIGHT, min(y, 2 ** 29), 0, 0)
        row_begin = at
        count, fault = read()
        if fault:
            return _fault_text(fault, y, 0, 0)
        runs = []
        x = 0
        for run in range(count):
            run_skip, fault = read()
            if not fault:
                length, fault = read()
            if fault:
                return _fault_text(fault, y, run, 0)
            if length == 0:
                return _fault_text(_native.ZERO_LENGTH, y, run, 0)
            x += run_skip + length
            if x > width:
                return _fault_text(_native.PAST_WIDTH, y, run, min(x, 2 ** 29))
            runs.append((x - length, length))
        rows.append((y, runs, row_begin, at))
        following = y + 1
    return None


def _native_text(error, width, height, kind):
    """What is wrong with the frame the compiled decoder's `error` is about."""
    if kind == _KEY:
        return str(_native_error(error, 1, width, height))[len("bad frame: "):]
    return "%d x %d ROW_DELTA %s" % (width, height,
                                     _fault_text(error.fault, error.row, error.run, error.x))


def _fault_text(fault, row, run, x):
    """The text of a ROW_DELTA fault (a PongRowRunsFault or PAST_HEIGHT) at listed row
    `row`."""
    if fault == _native.VARINT_TRUNCATED:
        return "data is truncated inside a varint (row %d)" % row
    if fault == _native.VARINT_TOO_LONG:
        return "data holds a varint longer than 5 bytes (row %d)" % row
    if fault == _native.ENDS_INSIDE_ROW:
        return "data is truncated: it ends inside row %d" % row
    if fault == _native.PAST_HEIGHT:
        return "data lists row %d, past the height" % row
    if fault == _native.ZERO_LENGTH:
        return "run %d of row %d has length 0" % (run, row)
    return "run %d of row %d ends at x = %d, past the width" % (run, row, x)


def _encoding_name(encoding):
    try:
        return pong_pb2.FrameEncoding.Name(int(encoding))
    except ValueError:
        return "encoding %d" % encoding


def _world_list(world_ids):
    ids = [str(w) for w in world_ids.tolist()]
    return ", ".join(ids[:_NAMED]) + (" and %d more" % (len(ids) - _NAMED)
                                      if len(ids) > _NAMED else "")


def _name_worlds(world_ids, held):
    """'world W (holding frame N)' or 'worlds W1, W2 (holding frames N1, N2)'."""
    if world_ids.size == 1:
        return "world %d (%s)" % (world_ids[0], "holding frame %d" % held[0] if held[0]
                                  else "holding no frame")
    named = held[:_NAMED].tolist()
    return "worlds %s (holding frames %s)" % (
        _world_list(world_ids), ", ".join(str(n) if n else "none" for n in named)
        + (", ..." if held.size > _NAMED else ""))
