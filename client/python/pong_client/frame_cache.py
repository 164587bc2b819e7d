"""FrameCache: the last frame of each FRAME_ENCODING_ROW_DELTA world of an environment.

A ROW_DELTA world's Step frame lists only the rows that changed since the world's previous
reply frame (docs/protocol.md, "Frames and encodings"); its Reset's frame, and a Step's with
Step.full_frame, is a ROW_RUNS key frame. Each frame carries a number, its base's being one
less. The cache holds each world's frame with its number and takes a batch of the worlds'
frames onto them (a key frame replaces a world's frame, a delta replaces the rows it lists),
by the compiled decoder (native/row_delta.h) when it is loaded, else frame by frame in Python
(the same frames and errors). For "packed" observations the frames are held as PACKED_BITS
and decoded as a PACKED_BITS world's; for "pixels" and "runs" as ROW_RUNS data (a delta's rows
spliced into the held frame's), decoded as a ROW_RUNS world's: an environment's observations
are those of a PACKED_BITS world of the same seed and config.

A world whose frame is lost (a failed or unanswered request, a delta against another frame
than the one held, a frame that does not decode) holds nothing until a key frame comes: its
next Step asks one (full_frame). Every such loss raises a PongError naming the world, the
numbers and that the next step asks a full frame; no frame is ever drawn on a wrong base.

The environment, not the Client, holds the frames: the Client hands out each reply's frames
as the server sent them (decode_frame and the low-level API see the wire), and the
environment is where frames become observations and where a lost reply is known.
"""

import ctypes

import numpy as np

from pong.v1 import pong_pb2

from . import _native
from .errors import FrameError, PongError, PongTimeout
from .observation_batch import ObservationBatch
from .row_runs import (RowRuns, _native_error, packed_size, paint_row_runs, parse_row_runs,
                       target_array)

_ROW_RUNS = pong_pb2.FRAME_ENCODING_ROW_RUNS
_ROW_DELTA = pong_pb2.FRAME_ENCODING_ROW_DELTA
# PongRowDeltaKind (native/row_delta.h), and each FrameEncoding value's (the last for every
# value past it, the first for every negative one).
_OTHER, _KEY, _DELTA = 0, 1, 2
_KINDS = np.zeros(max(_ROW_RUNS, _ROW_DELTA) + 2, dtype=np.int32)
_KINDS[_ROW_RUNS], _KINDS[_ROW_DELTA] = _KEY, _DELTA
# PongRowDeltaFault values of a frame not taken before its data is read.
_NOT_A_FRAME, _OTHER_SIZE, _OTHER_BASE = 9, 10, 11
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
        if packed:
            self._frames = np.zeros((count, packed_size(height, width)), dtype=np.uint8)
            self._numbers = np.zeros(count, dtype=np.uint64)  # 0: none held
            self._view = self._frames.reshape(-1).view()
            self._view.flags.writeable = False  # decoders copy it, never hand it out
            self._sizes = np.full(count, self._frames.shape[1], dtype=np.int64)
        else:
            # Two sets of frames, the one held and the next, swapped by each take.
            self._held, self._next = _Held(count), _Held(count)
        self._encoding = np.full(count, pong_pb2.FRAME_ENCODING_PACKED_BITS if packed
                                 else _ROW_RUNS, dtype=np.int64)
        self._faults = np.zeros(count, dtype=np.int32)
        self._faults_at = self._faults.ctypes.data
        self._error = _native.Error()
        self._batch = _native.RowDeltaBatch()

    @property
    def numbers(self):
        """Each world's number of the frame held, 0 where none is."""
        return self._numbers if self.packed else self._held.numbers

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
        sizes = self._held.sizes
        begin = int(sizes[:index].sum())
        return paint_row_runs(self._held.data[begin:begin + sizes[index]],
                              sizes[index:index + 1].copy(), self.width, self.height,
                              packed=True)[0]

    def lost(self, error):
        """Forgets every world's frame after `error` (a PongError: a request failed or went
        unanswered, so the frames it would have brought are unknown) and returns the error to
        raise: the same class, code and server message, its text saying what was lost."""
        held = self.numbers.copy()
        self.numbers[:] = 0
        worlds = _name_worlds(self.world_ids, held)
        one = self.world_ids.size == 1
        if isinstance(error, PongTimeout):
            # The Client has replaced its socket: the server takes the new connection for
            # another client, which may not step this one's worlds.
            next_step = ("after a timeout the connection is new and the server no longer "
                         "takes %s as this client's: create %s again"
                         % ("the world" if one else "the worlds", "it" if one else "them"))
        else:
            next_step = _NEXT if one else "the next step asks each a full frame"
        lost = "the %s of ROW_DELTA %s %s lost: %s" % (
            "frame" if one else "frames", worlds, "is" if one else "are", next_step)
        return type(error)("%s; %s" % (error, lost),
                           code=error.code, server_message=error.server_message,
                           endpoint=error.endpoint)

    def take(self, batch):
        """Takes `batch` (an ObservationBatch holding one frame of each world, in order) onto
        the frames held; decode() then gives their observations.

        Raises FrameError naming the first world whose frame was not taken (a delta against
        another frame than the one held, or a frame that does not decode), its numbers and
        that its next step asks a full frame; the worlds whose frames were taken hold them,
        the others nothing."""
        count = self.world_ids.size
        if len(batch) != count or (batch.world_id != self.world_ids).any():
            raise self.lost(PongError("a batch of worlds %s does not answer worlds %s"
                                      % (batch.world_id.tolist(), self.world_ids.tolist())))
        kinds = _KINDS.take(batch.encoding, mode="clip")
        data = np.ascontiguousarray(batch.data, dtype=np.uint8)
        sizes = np.ascontiguousarray(batch.data_size, dtype=np.int64)
        widths = np.ascontiguousarray(batch.width, dtype=np.int64)
        heights = np.ascontiguousarray(batch.height, dtype=np.int64)
        numbers = np.ascontiguousarray(batch.number, dtype=np.uint64)
        # The numbers held before, for the errors (the packed frames' are overwritten).
        held = self._numbers.copy() if self.packed else self._held.numbers
        if _native.library is not None:
            b = self._batch
            b.data, b.sizes, b.kinds = data.ctypes.data, sizes.ctypes.data, kinds.ctypes.data
            b.widths, b.heights = widths.ctypes.data, heights.ctypes.data
            b.numbers, b.count = numbers.ctypes.data, count
            if self.packed:
                bad = _native.library.PongRowDeltaTake(
                    ctypes.byref(b), self.width, self.height, self._frames.ctypes.data,
                    self._numbers.ctypes.data, self._faults_at, ctypes.byref(self._error))
            else:
                self._next.reserve(self._held.struct.bytes + data.size)
                bad = _native.library.PongRowDeltaSplice(
                    ctypes.byref(b), self.width, self.height, ctypes.byref(self._held.struct),
                    ctypes.byref(self._next.struct), self._faults_at, ctypes.byref(self._error))
                self._held, self._next = self._next, self._held
            texts = {} if not bad else self._texts(data, sizes, kinds, widths, heights,
                                                    numbers, held)
        else:
            texts = self._take_numpy(data, sizes, kinds, widths, heights, numbers, held)
        if texts:
            first = min(texts)
            more = len(texts) - 1
            raise FrameError("world %d: %s; %s%s"
                             % (self.world_ids[first], texts[first], _NEXT,
                                "" if not more else " (and %d more world%s: %s)"
                                % (more, "s" * (more > 1), _world_list(
                                    self.world_ids[sorted(texts)[1:]]))))

    def decode(self, obs_type, batch, out=None):
        """The observations (ObsType `obs_type`, into `out` as ObsType.decode_batch) of the
        frames held after take(batch): PACKED_BITS frames held are decoded as a PACKED_BITS
        world's; ROW_RUNS frames held are checked data, which the compiled decoder's writers
        read with no second check."""
        if self.packed:
            return obs_type.decode_batch(_replaced(batch, self._encoding, self._view,
                                                   self._sizes), out)
        if _native.library is None or obs_type.packed:
            return obs_type.decode_batch(_replaced(batch, self._encoding, self._held.view(),
                                                   self._held.sizes), out)
        count = self.world_ids.size
        data = self._held.data
        if obs_type.runs:
            offsets = np.zeros(count + 1, dtype=np.int64)
            np.cumsum(self._held.runs, out=offsets[1:])
            y, x, length = (np.empty(int(offsets[-1]), dtype=np.int64) for _ in range(3))
            _native.library.PongRowRunsRuns(data.ctypes.data, count, self.height, y.ctypes.data,
                                            x.ctypes.data, length.ctypes.data)
            return RowRuns(self.height, self.width, offsets, y, x, length)
        out = target_array(out, (count, self.height, self.width))
        _native.library.PongRowRunsPixels(data.ctypes.data, count, self.width, self.height,
                                          out.ctypes.data)
        return out

    def _precheck(self, kind, width, height, number, held):
        """What keeps a frame from being taken before its data is read (a PongRowDeltaFault),
        or 0, as native/row_delta.cc's Precheck."""
        if kind == _OTHER:
            return _NOT_A_FRAME
        if width != self.width or height != self.height:
            return _OTHER_SIZE
        if kind == _DELTA and (held == 0 or held + 1 != number):
            return _OTHER_BASE
        return 0

    def _precheck_text(self, fault, encoding, width, height, number, held):
        if fault == _NOT_A_FRAME:
            return ("frame %d is %s, but a ROW_DELTA world sends ROW_RUNS key frames and "
                    "ROW_DELTA frames" % (number, _encoding_name(encoding)))
        if fault == _OTHER_SIZE:
            return "frame %d is %d x %d, the world's frames %d x %d" % (
                number, width, height, self.width, self.height)
        return ("frame %d is FRAME_ENCODING_ROW_DELTA against frame %d, but this environment "
                "holds %s" % (number, number - 1, "no frame of the world" if held == 0
                              else "frame %d" % held))

    def _texts(self, data, sizes, kinds, widths, heights, numbers, held):
        """{index: what is wrong} of the frames the compiled decoder did not take (faults),
        the first from its error, the others found again by the numpy path."""
        begins = np.cumsum(sizes) - sizes
        scratch = np.zeros(packed_size(self.height, self.width), dtype=np.uint8)
        texts = {}
        for index in np.flatnonzero(self._faults).tolist():
            fault = int(self._faults[index])
            number = int(numbers[index])
            if fault >= _NOT_A_FRAME:
                texts[index] = self._precheck_text(fault, self._encoding_of(kinds[index]),
                                                   widths[index], heights[index], number,
                                                   int(held[index]))
                continue
            if index == self._error.frame:
                text = _native_text(self._error, self.width, self.height, kinds[index])
            else:
                text = _take_one(data[begins[index]:begins[index] + sizes[index]],
                                 kinds[index], self.width, self.height, scratch)
            texts[index] = _decode_text(kinds[index], number, text)
        return texts

    @staticmethod
    def _encoding_of(kind):
        return {_KEY: _ROW_RUNS, _DELTA: _ROW_DELTA}.get(int(kind), -1)

    def _take_numpy(self, data, sizes, kinds, widths, heights, numbers, held):
        """take() without the compiled decoder, frame by frame: {index: what is wrong}."""
        texts = {}
        begins = (np.cumsum(sizes) - sizes).tolist()
        if not self.packed:
            held_begins = (np.cumsum(self._held.sizes) - self._held.sizes).tolist()
            pieces, runs = [], []
        for index, kind in enumerate(kinds.tolist()):
            number = int(numbers[index])
            frame = data[begins[index]:begins[index] + sizes[index]]
            fault = self._precheck(kind, widths[index], heights[index], number,
                                   int(held[index]))
            text = piece = None
            if fault:
                text = self._precheck_text(fault, self._encoding_of(kind), widths[index],
                                           heights[index], number, int(held[index]))
            elif self.packed:
                text = _take_one(frame, kind, self.width, self.height, self._frames[index])
            else:
                own = self._held.data[held_begins[index]:
                                      held_begins[index] + self._held.sizes[index]]
                piece, text = _splice_one(frame, kind, self.width, self.height, own)
            if not self.packed:
                if piece is None:  # not taken: the held frame goes on as it was
                    pieces.append(self._held.data[held_begins[index]:
                                                  held_begins[index] + self._held.sizes[index]])
                    runs.append(self._held.runs[index])
                else:
                    pieces.append(piece)
                    runs.append(parse_row_runs(piece, np.array([piece.size]), self.width,
                                               self.height).offsets[-1])
            if text is not None and not fault:
                text = _decode_text(kind, number, text)
            if text is not None:
                texts[index] = text
        taken = np.ones(kinds.size, dtype=bool)
        taken[list(texts)] = False
        if self.packed:
            self._numbers[:] = np.where(taken, numbers, np.uint64(0))
        else:
            joined = np.concatenate(pieces) if pieces else np.zeros(0, dtype=np.uint8)
            self._next.reserve(joined.size)
            self._next.data[:joined.size] = joined
            self._next.struct.bytes = joined.size
            self._next.sizes[:] = [piece.size for piece in pieces]
            self._next.runs[:] = runs
            self._next.numbers[:] = np.where(taken, numbers, np.uint64(0))
            self._held, self._next = self._next, self._held
        return texts


class _Held:
    """One set of the worlds' ROW_RUNS frames (PongRowDeltaHeld, native/row_delta.h)."""

    def __init__(self, count):
        self.data = np.zeros(0, dtype=np.uint8)  # each world's frame in turn, then spare room
        self.sizes = np.zeros(count, dtype=np.int64)
        self.runs = np.zeros(count, dtype=np.int64)
        self.numbers = np.zeros(count, dtype=np.uint64)
        self.struct = _native.RowDeltaHeld()
        s = self.struct
        s.sizes, s.runs, s.numbers = (a.ctypes.data for a in (self.sizes, self.runs,
                                                               self.numbers))
        self.reserve(1)

    def reserve(self, size):
        """Room for `size` bytes of frames (what is held is kept only while none is needed)."""
        if self.data.size < size:
            self.data = np.zeros(max(size, 2 * self.data.size), dtype=np.uint8)
            self.struct.data = self.data.ctypes.data

    def view(self):
        view = self.data[:self.struct.bytes]
        view.flags.writeable = False
        return view


def _replaced(batch, encoding, data, sizes):
    """`batch` with the frames `data` (sizes `sizes`) of `encoding` in place of its own."""
    return ObservationBatch(
        world_id=batch.world_id, reward=batch.reward, terminated=batch.terminated,
        truncated=batch.truncated, episode=batch.episode, step=batch.step, width=batch.width,
        height=batch.height, encoding=encoding, data=data, data_size=sizes,
        number=batch.number)


def _decode_text(kind, number, text):
    what = "key frame" if kind == _KEY else "FRAME_ENCODING_ROW_DELTA frame"
    return "%s %d: %s" % (what, number, text)


def _splice_one(data, kind, width, height, held):
    """(frame, what is wrong): ROW_RUNS `data` as it is, or ROW_DELTA `data`'s rows spliced
    into `held` (a ROW_RUNS frame), as a uint8 array; (None, text) when it does not decode."""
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
    list of ints) list to `rows`, [begin, end) the row's bytes as ROW_RUNS writes a row;
    returns what is wrong with them (the text of the compiled decoder's fault,
    native/row_delta.cc, in the same byte order), or None."""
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
