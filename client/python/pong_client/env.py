"""PongEnv: a Gymnasium-style environment over one world of a pong-server.

    with pong_client.PongEnv("tcp://127.0.0.1:5555", seed=1) as env:
        obs, info = env.reset()
        obs, reward, terminated, truncated, info = env.step(pong_client.UP)

When Gymnasium (1.x) is importable the class is a gymnasium.Env and its spaces are
Gymnasium's, so gymnasium.utils.env_checker.check_env accepts it and Gymnasium's wrappers
(RecordEpisodeStatistics, RecordVideo with render_mode="rgb_array", FrameStackObservation)
wrap it. Gymnasium is not required: without it the spaces are pong_client.spaces.Discrete and
Box, which carry the same attributes.
"""

import numpy as np

from pong.v1 import pong_pb2

from .client import DEFAULT_ENDPOINT
from .env_base import EnvBase
from .frames import decode_frame
from .observation_batch import ObservationBatch
from . import spaces

try:
    import gymnasium
    _Base = gymnasium.Env
except ImportError:
    gymnasium = None
    _Base = object

# The actions, by index. Both paddles move together; up decreases y (row 0 is the top).
# On the wire each is its index + 1 (pong.v1.Action: ACTION_UP = 1, ...).
UP = 0
DOWN = 1
STEADY = 2
ACTION_NAMES = ("UP", "DOWN", "STEADY")
# The wire value (pong_pb2.Action) of each action index.
WIRE_ACTIONS = (pong_pb2.ACTION_UP, pong_pb2.ACTION_DOWN, pong_pb2.ACTION_STEADY)


def _space_classes():
    """(Discrete, Box): Gymnasium's when it is importable, else pong_client.spaces'."""
    if gymnasium is not None:
        return gymnasium.spaces.Discrete, gymnasium.spaces.Box
    return spaces.Discrete, spaces.Box


class PongEnv(EnvBase, _Base):
    """One lock-step Pong world on a server, created on construction, closed by close().
    A gymnasium.Env when Gymnasium is importable (the module's docstring).

    Args:
        endpoint: the server's request endpoint.
        seed: the world's RNG seed (uint64); also seeds action_space.sample().
        config: None, a pong_pb2.WorldConfig or a dict of overrides, e.g. {"max_steps": 200}.
        encoding: the wire frame encoding (pong_pb2.FRAME_ENCODING_PACKED_BITS, _BYTES,
            _ROW_RUNS or _ROW_DELTA); observations are the same array whichever it is. With
            ROW_DELTA (each step's frame the rows that changed) the env keeps the world's last
            frame (frame_cache.py); after a lost reply or a frame that does not apply, step()
            raises a PongError saying so and the next step asks the frame whole.
        timeout_ms: the longest any call waits for the server.
        client: a pong_client.Client to use instead of opening one (not closed by close()).
        obs_type: "pixels" (the default), "packed" or "runs" (obs_type.py).
        render_mode: None, or "rgb_array": render() returns the latest frame as a uint8 array
            (height, width, 3), 255 where a pixel is on, whatever obs_type is. To watch the
            world live instead, open it in pong-web (docs/WEB.md): `/?world=<world_id>`.

    Attributes:
        action_space: Discrete(3): UP = 0, DOWN = 1, STEADY = 2.
        observation_space: Box(0, 1, (height, width), uint8), row 0 at the top; with
            obs_type="packed" Box(0, 255, (ceil(height * width / 8),), uint8); with "runs"
            RowRunsSpace(height, width) (not a Gymnasium space: check_env needs "pixels" or
            "packed"). Gymnasium's Discrete and Box when it is importable.
        reward_range: (reward_min, reward_max) from the world's spec, (-1.0, 1.0).
        spec_proto: the world's pong_pb2.WorldSpec; world_id: its id.

    Observations are new uint8 arrays of shape (height, width) holding 0/1 (default
    (200, 300)), or the packed bytes, or a RowRuns of one frame. step() raises ValueError for
    an action outside 0..2 and PongError (or PongTimeout) when the server reports an error or
    does not answer, e.g. a step before reset() or after the episode ended is
    ERROR_CODE_FAILED_PRECONDITION.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, endpoint=DEFAULT_ENDPOINT, seed=0, config=None,
                 encoding=pong_pb2.FRAME_ENCODING_PACKED_BITS, timeout_ms=5000, client=None,
                 obs_type="pixels", render_mode=None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError("render_mode must be None or 'rgb_array', got %r" % (render_mode,))
        self.render_mode = render_mode
        self._frame = None  # the latest pong_pb2.Frame, or packed frame (ROW_DELTA), for render()
        # The world's own episode number of the latest frame (as pong-web lists it), and
        # what info["world_episode"] counts from: the world's episode before the last seeded
        # reset.
        self.episode = None
        self._episode_base = 0
        self.world_id = None
        self._open((seed,), endpoint, timeout_ms, client, config, encoding, obs_type)
        self.spec_proto = spec = self._worlds.specs[0]
        self.world_id = spec.world_id
        discrete, box = _space_classes()
        self.action_space = discrete(len(spec.actions) or 3, seed=seed)
        self.observation_space = self._obs_type.box(box, seed=seed)
        self.reward_range = (spec.reward_min, spec.reward_max)

    def reset(self, seed=None, options=None):
        """Starts a new episode, reseeding the world first when `seed` is not None.

        Returns (obs, info) with info = {"world_id", "world_episode", "world_step"}:
        "world_episode" is 1 for the first episode after the last reset with a seed (or after
        creation), so that a reseeded run repeats its infos as well as its observations
        (Gymnasium's check_env compares them); the world's own count is `self.episode`. Not
        "episode", which Gymnasium's RecordEpisodeStatistics adds. `options` is accepted for
        Gymnasium compatibility and must be None or empty.
        """
        if options:
            raise ValueError("PongEnv.reset takes no options, got %r" % (options,))
        if seed is not None:
            if gymnasium is not None:
                gymnasium.Env.reset(self, seed=int(seed))  # seeds Gymnasium's np_random
            self.action_space.seed(int(seed))
        observation = self._run(self._worlds.live().reset, self.world_id, seed)
        if seed is not None:
            self._episode_base = observation.episode - 1
        return self._observe(observation), self._info(observation)

    def step(self, action):
        """Takes one step; returns (obs, reward, terminated, truncated, info).

        terminated: the puck left (reward -1); truncated: the step cap was reached.
        """
        if (isinstance(action, (bool, np.bool_)) or not isinstance(action, (int, np.integer))
                or not 0 <= action < 3):
            raise ValueError("action must be UP (0), DOWN (1) or STEADY (2), got %r"
                             % (action,))
        full_frame = self._frames is not None and bool(self._frames.wants_full_frame()[0])
        observation = self._run(self._worlds.live().step, self.world_id, WIRE_ACTIONS[action],
                                full_frame)
        return (self._observe(observation), observation.reward, observation.terminated,
                observation.truncated, self._info(observation))

    def render(self):
        """With render_mode="rgb_array", the latest frame as a new uint8 array (height, width,
        3), 255 on and 0 off; None before the first reset() or without a render_mode."""
        if self.render_mode is None or self._frame is None:
            return None
        if self._frames is None:
            pixels = decode_frame(self._frame)
        else:
            pixels = np.unpackbits(self._frame, count=self._frames.height * self._frames.width
                                   ).reshape(self._frames.height, self._frames.width)
        pixels *= np.uint8(255)
        return np.repeat(pixels[:, :, np.newaxis], 3, axis=2)

    def _describe(self):
        return "world_id=%s" % self.world_id

    def _observe(self, observation):
        """The observation of a pong_pb2.Observation's frame, kept for render()."""
        if self._frames is None:
            self._frame = observation.frame
            return self._obs_type.decode_frame(observation.frame)
        self._frame = None
        observations = self._decode(ObservationBatch.from_observations((observation,)))
        if self.render_mode is not None:
            self._frame = self._frames.packed_frame(0)
        return observations if self._obs_type.runs else observations[0]

    def _info(self, observation):
        self.episode = observation.episode
        return {"world_id": observation.world_id,
                "world_episode": observation.episode - self._episode_base,
                "world_step": observation.step}
