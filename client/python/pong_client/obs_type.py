"""The observation types of PongEnv and PongVectorEnv: what one world's observation is.

"pixels" (the default, Gymnasium's usual image observation): a uint8 (height, width) array of
0/1, row 0 at the top; its space is Box(0, 1, (height, width), uint8).

"packed": the frame's pixels as the wire's PACKED_BITS bytes, a uint8 (ceil(height * width /
8),) array, row-major, most significant bit first; its space is Box(0, 255, (n,), uint8).
numpy.unpackbits(obs, count=height * width).reshape(height, width) gives the "pixels"
observation (for a batch, np.unpackbits(obs, axis=-1, count=...)). Eight times smaller, and
from PACKED_BITS frames a copy of the wire bytes with no unpacking.
"""

import numpy as np

from .frames import decode_batch, decode_frame, packed_size

OBS_TYPES = ("pixels", "packed")


def check_obs_type(name):
    """Raises ValueError unless `name` is one of OBS_TYPES."""
    if name not in OBS_TYPES:
        raise ValueError("obs_type must be one of %s, got %r"
                         % (", ".join(map(repr, OBS_TYPES)), name))


class ObsType:
    """One observation type (OBS_TYPES) for frames of height x width.

    shape: one observation's shape; high: the largest value of an element (1 or 255);
    packed: whether it is "packed".
    """

    def __init__(self, name, height, width):
        check_obs_type(name)
        self.name = name
        self.packed = name == "packed"
        self.shape = (packed_size(height, width),) if self.packed else (height, width)
        self.high = 255 if self.packed else 1

    def box(self, box_class, count=None):
        """The observation space as a `box_class` (pong_client.spaces.Box or Gymnasium's):
        of one world, or of `count` worlds stacked."""
        shape = self.shape if count is None else (count,) + self.shape
        return box_class(0, self.high, shape, np.uint8)

    def decode_frame(self, frame):
        """One world's observation of a pong_pb2.Frame (a new array)."""
        return decode_frame(frame, packed=self.packed)

    def decode_batch(self, batch, out=None):
        """The observations of an ObservationBatch's frames, stacked: into `out` when given,
        else a new array."""
        return decode_batch(batch, out=out, packed=self.packed)
