"""Minimal Gymnasium-style space descriptions, so PongEnv does not require Gymnasium.

They carry the attributes RL code reads (n, shape, dtype, low, high), test membership with
contains(), and sample() from their own numpy Generator (PCG64), seeded explicitly: the same
seed gives the same samples on every machine. There is no global random state.
"""

import numpy as np

from .row_runs import RowRuns


class Discrete:
    """The integers start, start + 1, ..., start + n - 1 (like gymnasium.spaces.Discrete)."""

    def __init__(self, n, start=0, seed=None):
        self.n = int(n)
        self.start = int(start)
        self.shape = ()
        self.dtype = np.dtype(np.int64)
        self._rng = np.random.default_rng(seed)

    def seed(self, seed):
        """Reseeds the generator used by sample()."""
        self._rng = np.random.default_rng(seed)

    def sample(self):
        """A uniformly drawn member, as a Python int."""
        return self.start + int(self._rng.integers(self.n))

    def contains(self, x):
        """True when x is an integer (Python or numpy) in range."""
        if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)):
            return False
        return self.start <= int(x) < self.start + self.n

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return "Discrete(%d)" % self.n if self.start == 0 else "Discrete(%d, start=%d)" % (
            self.n, self.start)


class Box:
    """Arrays of a fixed shape and dtype with every element in [low, high]."""

    def __init__(self, low, high, shape, dtype, seed=None):
        self.low = low
        self.high = high
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        self._rng = np.random.default_rng(seed)

    def seed(self, seed):
        """Reseeds the generator used by sample()."""
        self._rng = np.random.default_rng(seed)

    def sample(self):
        """An array of uniformly drawn integers in [low, high] (integer dtypes only)."""
        return self._rng.integers(self.low, self.high, size=self.shape, endpoint=True,
                                  dtype=self.dtype)

    def contains(self, x):
        """True when x is an array of this shape and dtype with every value in range."""
        x = np.asarray(x)
        return (x.shape == self.shape and x.dtype == self.dtype
                and bool(np.all(x >= self.low)) and bool(np.all(x <= self.high)))

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return "Box(%s, %s, %s, %s)" % (self.low, self.high, self.shape, self.dtype.name)


class MultiDiscrete:
    """Integer vectors whose element i is in 0 .. nvec[i] - 1 (like
    gymnasium.spaces.MultiDiscrete): the action space of a vector environment."""

    def __init__(self, nvec, seed=None):
        self.nvec = np.array(nvec, dtype=np.int64)
        self.shape = self.nvec.shape
        self.dtype = np.dtype(np.int64)
        self._rng = np.random.default_rng(seed)

    def seed(self, seed):
        """Reseeds the generator used by sample()."""
        self._rng = np.random.default_rng(seed)

    def sample(self):
        """An int64 array with each element drawn uniformly from its range."""
        return self._rng.integers(self.nvec, dtype=np.int64)

    def contains(self, x):
        """True when x is an integer array of this shape with every element in range."""
        x = np.asarray(x)
        return (x.shape == self.shape and x.dtype.kind in "iu"
                and bool(np.all((x >= 0) & (x < self.nvec))))

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return "MultiDiscrete(%s)" % self.nvec


class RowRunsSpace:
    """The RowRuns (row_runs.py) of frames of height x width: of one frame (count None) or of
    `count` frames, the observation space of obs_type="runs" (Gymnasium has no space for a
    variable number of runs, so this one serves with or without Gymnasium)."""

    def __init__(self, height, width, count=None, seed=None):
        self.height = int(height)
        self.width = int(width)
        self.count = count
        self.shape = None
        self.dtype = None
        self._rng = np.random.default_rng(seed)

    def seed(self, seed):
        """Reseeds the generator used by sample()."""
        self._rng = np.random.default_rng(seed)

    def sample(self):
        """The runs of frames whose pixels are each lit with probability 0.01."""
        frames = 1 if self.count is None else self.count
        return RowRuns.from_pixels(self._rng.random((frames, self.height, self.width)) < 0.01)

    def contains(self, x):
        """True when x is a RowRuns of this many frames of this size whose runs lie inside
        the frame, in order and not overlapping (they may touch)."""
        if not isinstance(x, RowRuns) or (x.height, x.width) != (self.height, self.width):
            return False
        if len(x) != (1 if self.count is None else self.count):
            return False
        runs = x.y.size
        if (x.offsets[0] != 0 or x.offsets[-1] != runs or (np.diff(x.offsets) < 0).any()
                or x.x.size != runs or x.length.size != runs):
            return False
        if not runs:
            return True
        frame = np.repeat(np.arange(len(x)), np.diff(x.offsets))
        begin = (frame * self.height + x.y) * self.width + x.x
        return bool((x.y >= 0).all() and (x.y < self.height).all() and (x.x >= 0).all()
                    and (x.length >= 1).all() and (x.x + x.length <= self.width).all()
                    and (begin[1:] >= begin[:-1] + x.length[:-1]).all())

    def __contains__(self, x):
        return self.contains(x)

    def __repr__(self):
        return "RowRunsSpace(%d x %d%s)" % (self.width, self.height,
                                            "" if self.count is None else ", %d frames"
                                            % self.count)
