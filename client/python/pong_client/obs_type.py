"""The observation types of PongEnv and PongVectorEnv: what one world's observation is.

"pixels" (the default, Gymnasium's usual image observation): a uint8 (height, width) array of
0/1, row 0 at the top; its space is Box(0, 1, (height, width), uint8).

"packed": the frame's pixels as the wire's PACKED_BITS bytes, a uint8 (ceil(height * width /
8),) array, row-major, most significant bit first; its space is Box(0, 255, (n,), uint8).
numpy.unpackbits(obs, count=height * width).reshape(height, width) gives the "pixels"
observation (for a batch, np.unpackbits(obs, axis=-1, count=...)). Eight times smaller, and
from PACKED_BITS frames a copy of the wire bytes with no unpacking.

"runs": the frame's lit pixels as horizontal runs, a RowRuns (row_runs.py) of flat arrays y,
x, length with per-frame offsets: one RowRuns for a whole vector step (not an array per
world); obs.pixels() paints them. Its space is spaces.RowRunsSpace. From ROW_RUNS frames the
runs as sent, with no pixel painted: the cheapest observation of that encoding.
"""

import numpy as np

from .frames import decode_batch, decode_batch_runs, decode_frame, decode_runs, packed_size
from .spaces import RowRunsSpace

OBS_TYPES = ("pixels", "packed", "runs")


def check_obs_type(name):
    """Raises ValueError unless `name` is one of OBS_TYPES."""
    if name not in OBS_TYPES:
        raise ValueError("obs_type must be one of %s, got %r"
                         % (", ".join(map(repr, OBS_TYPES)), name))


class ObsType:
    """One observation type (OBS_TYPES) for frames of height x width.

    shape: one observation's shape (None for "runs"); high: the largest value of an array
    element (1 or 255); packed, runs: whether it is "packed", "runs".
    """

    def __init__(self, name, height, width):
        check_obs_type(name)
        self.name = name
        self.packed = name == "packed"
        self.runs = name == "runs"
        self.height, self.width = height, width
        self.shape = None if self.runs else (
            (packed_size(height, width),) if self.packed else (height, width))
        self.high = 255 if self.packed else 1

    def box(self, box_class, count=None, seed=None):
        """The observation space, a `box_class` (pong_client.spaces.Box or Gymnasium's) or,
        for "runs", a RowRunsSpace: of one world, or of `count` worlds stacked."""
        if self.runs:
            return RowRunsSpace(self.height, self.width, count, seed=seed)
        shape = self.shape if count is None else (count,) + self.shape
        return box_class(0, self.high, shape, np.uint8)

    def decode_frame(self, frame):
        """One world's observation of a pong_pb2.Frame (new arrays)."""
        return decode_runs((frame,)) if self.runs else decode_frame(frame, packed=self.packed)

    def decode_batch(self, batch, out=None):
        """The observations of an ObservationBatch's frames, stacked: into `out` when given
        (not for "runs"), else new arrays."""
        if self.runs:
            return decode_batch_runs(batch)
        return decode_batch(batch, out=out, packed=self.packed)
