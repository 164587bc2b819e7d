"""PongVectorEnv: many Pong worlds of one server behind Gymnasium 1.x's vector API.

    with pong_client.PongVectorEnv(16, "tcp://127.0.0.1:5555", seed=1) as envs:
        obs, infos = envs.reset()                    # obs: uint8 (16, 200, 300) of 0/1
        obs, rewards, terminations, truncations, infos = envs.step(envs.action_space.sample())

Every reset() and step() is one Batch request for all the worlds (split at the server's
max_batch_items; one pipelined request per world on a server without batches): a step's
request is built by a few numpy calls (batch_builder.py), its reply read once into an
ObservationBatch and its frames decoded by one vectorized pass for the whole batch, into
"pixels" (the default), the PACKED_BITS bytes (obs_type="packed") or the frames' row runs
(obs_type="runs"; obs_type.py).

Autoreset is Gymnasium's default NEXT_STEP mode: the step after a sub-environment's episode
ends resets it instead of stepping it, ignoring its action, and returns its first observation
with reward 0 and both flags false.

When Gymnasium is importable the class is a gymnasium.vector.VectorEnv and its spaces are
Gymnasium's; without it the spaces are pong_client.spaces stand-ins with the same attributes.
"""

import enum

import numpy as np

from pong.v1 import pong_pb2

from . import spaces
from .batch_builder import BatchBuilder
from .client import DEFAULT_ENDPOINT, reset_item, step_item
from .env import WIRE_ACTIONS
from .env_base import EnvBase

try:
    import gymnasium
    from gymnasium.vector import VectorEnv as _Base
except ImportError:
    gymnasium = None
    _Base = object


try:
    from gymnasium.vector import AutoresetMode
except ImportError:
    class AutoresetMode(enum.Enum):
        """Stands in for gymnasium.vector.AutoresetMode (same members and values)."""

        NEXT_STEP = "NextStep"
        SAME_STEP = "SameStep"
        DISABLED = "Disabled"


def _spaces(num_envs, obs_type, seed):
    """(single_action, single_observation, action, observation) spaces."""
    if gymnasium is not None:
        box, discrete, multi = (gymnasium.spaces.Box, gymnasium.spaces.Discrete,
                                gymnasium.spaces.MultiDiscrete)
    else:
        box, discrete, multi = spaces.Box, spaces.Discrete, spaces.MultiDiscrete
    return (discrete(3, seed=seed), obs_type.box(box, seed=seed),
            multi(np.full(num_envs, 3), seed=seed), obs_type.box(box, num_envs, seed=seed))


# The wire value (pong_pb2.Action) of each action index, for indexing with an action array.
_WIRE_ACTIONS = np.array(WIRE_ACTIONS, dtype=np.uint8)


class PongVectorEnv(EnvBase, _Base):
    """`num_envs` lock-step Pong worlds on one server, created on construction (world i with
    seed `seed + i`), closed by close().

    Args:
        num_envs: the number of worlds (>= 1).
        endpoint: the server's request endpoint.
        seed: world i's RNG seed is seed + i; also seeds action_space.sample().
        config: None, a pong_pb2.WorldConfig or a dict of overrides for every world.
        encoding: the wire frame encoding (PACKED_BITS, BYTES, ROW_RUNS or ROW_DELTA);
            observations are the same arrays whichever it is. With ROW_DELTA (each step's
            frames the rows that changed) the env keeps each world's last frame
            (frame_cache.py); after a lost reply or a frame that does not apply, step() raises
            a PongError saying which worlds lost theirs, and their next step asks it whole.
        timeout_ms: the longest any call waits for the server.
        client: a pong_client.Client to use instead of opening one (not closed by close()).
        obs_type: "pixels" (the default), "packed" or "runs" (obs_type.py).
        copy: as Gymnasium's vector envs: True returns new observation arrays; False returns
            this env's own array, overwritten by the next reset() or step() (no allocation
            per step). "runs" observations are new arrays every step either way.

    Attributes (Gymnasium's vector API):
        num_envs; single_action_space Discrete(3) (UP = 0, DOWN = 1, STEADY = 2);
        single_observation_space Box(0, 1, (height, width), uint8), or with obs_type="packed"
        Box(0, 255, (ceil(height * width / 8),), uint8), or with "runs"
        RowRunsSpace(height, width); action_space MultiDiscrete([3] * num_envs);
        observation_space the single one stacked num_envs times (for "runs" a
        RowRunsSpace of num_envs frames); metadata["autoreset_mode"] =
        AutoresetMode.NEXT_STEP.
        world_ids: the worlds' ids; world_specs: their pong_pb2.WorldSpec.

    Observations are uint8 arrays of shape (num_envs, height, width) holding 0/1, or
    (num_envs, ceil(height * width / 8)) packed bytes, or one RowRuns of num_envs frames;
    rewards float64, terminations and truncations bool arrays of shape (num_envs,). infos
    holds "world_id", "world_episode" and "world_step" arrays (the world's episode, 1 for the
    first after its last reset with a seed or after creation, as PongEnv's info, and the step
    in it; not "episode", which Gymnasium's RecordEpisodeStatistics adds), each with its
    Gymnasium "_key" mask (all true).
    step() raises ValueError for actions outside the action space, and PongError (or
    PongTimeout) for the first world the server reports an error for, e.g. a step before
    reset(); the worlds are then in an unknown state until the next reset().
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}
    render_mode = None
    spec = None

    def __init__(self, num_envs, endpoint=DEFAULT_ENDPOINT, seed=0, config=None,
                 encoding=pong_pb2.FRAME_ENCODING_PACKED_BITS, timeout_ms=5000, client=None,
                 obs_type="pixels", copy=True):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
                or num_envs < 1:
            raise ValueError("num_envs must be an integer >= 1, got %r" % (num_envs,))
        self.num_envs = int(num_envs)
        self._open([seed + i for i in range(self.num_envs)], endpoint, timeout_ms, client,
                   config, encoding, obs_type)
        self.closed = False
        self.world_ids = self._worlds.world_ids
        self.world_specs = self._worlds.specs
        (self.single_action_space, self.single_observation_space, self.action_space,
         self.observation_space) = _spaces(self.num_envs, self._obs_type, seed)
        self._obs = None if copy or self._obs_type.runs else np.zeros(
            self.observation_space.shape, dtype=np.uint8)
        # Each step is one Batch request per max_batch_items worlds, built by numpy; a server
        # without batches gets one request per world, each world's items serialized once.
        limit = self._worlds.client.max_batch_items
        self._batches = BatchBuilder(self.world_ids, limit) if limit else None
        self._step_items = [[[step_item(world_id, wire, full).SerializeToString()
                              for wire in WIRE_ACTIONS] for full in (False, True)]
                            for world_id in self.world_ids]
        self._reset_items = [reset_item(world_id).SerializeToString()
                             for world_id in self.world_ids]
        # Sub-environments whose episode ended on the last step: the next step resets them.
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._masks = np.ones(self.num_envs, dtype=bool)
        # Each world's episode before its last seeded reset: "world_episode" counts from it.
        self._episode_base = np.zeros(self.num_envs, dtype=np.int64)

    def reset(self, *, seed=None, options=None):
        """Starts a new episode in every world; returns (observations, infos).

        seed: None keeps each world's random stream; an int reseeds world i with seed + i
        (and action_space with seed); a list of num_envs ints (or None entries) reseeds each
        world with its own. `options` is accepted for Gymnasium compatibility and must be
        None or empty.
        """
        if options:
            raise ValueError("PongVectorEnv.reset takes no options, got %r" % (options,))
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError("reset needs %d seeds, got %d" % (self.num_envs, len(seeds)))
        if isinstance(seed, (int, np.integer)):
            if gymnasium is not None:
                super().reset(seed=int(seed))
            self.action_space.seed(int(seed))
            self.single_action_space.seed(int(seed))
        batch = self._run(self._worlds.live().run_observation_batch,
                          [reset_item(world_id, world_seed).SerializeToString()
                           for world_id, world_seed in zip(self.world_ids, seeds)])
        self._autoreset[:] = False
        seeded = np.array([s is not None for s in seeds], dtype=bool)
        self._episode_base[seeded] = np.asarray(batch.episode, dtype=np.int64)[seeded] - 1
        return self._unpack(batch)

    def step(self, actions):
        """Steps every world with its action (0..2) and returns (observations, rewards,
        terminations, truncations, infos); a world whose episode ended on the previous step
        is reset instead, its action ignored, with reward 0 and both flags false."""
        actions = np.asarray(actions)
        if (actions.shape != (self.num_envs,) or actions.dtype.kind not in "iu"
                or not np.all((actions >= 0) & (actions < 3))):
            raise ValueError("actions must be %d integers in 0..2 (UP, DOWN, STEADY), got %r"
                             % (self.num_envs, actions))
        resets = self._autoreset
        full = None if self._frames is None else self._frames.wants_full_frame()
        client = self._worlds.live()
        if self._batches is not None:
            batch = self._run(client.run_serialized_batches,
                              self._batches.build(_WIRE_ACTIONS[actions], resets, full))
        else:
            fulls = [False] * self.num_envs if full is None else full.tolist()
            batch = self._run(client.run_observation_batch,
                              [reset if pending else steps[whole][action]
                               for steps, reset, pending, whole, action
                               in zip(self._step_items, self._reset_items, resets.tolist(),
                                      fulls, actions.tolist())])
        rewards, terminations, truncations = batch.reward, batch.terminated, batch.truncated
        rewards[resets] = 0.0
        terminations[resets] = truncations[resets] = False
        # Set before the frames are decoded: after a FrameError the next step still resets
        # the worlds whose episodes ended.
        self._autoreset = terminations | truncations
        obs, infos = self._unpack(batch)
        return obs, rewards, terminations, truncations, infos

    def close(self, **kwargs):
        """Closes the worlds and, if owned, the connection. Idempotent. A server that is
        already gone is not an error here."""
        super().close()
        self.closed = True

    def _unpack(self, batch):
        """(observations, infos) of an ObservationBatch."""
        # World ids are 64-bit and unguessable: uint64, never through a float.
        infos = {"world_id": batch.world_id,
                 "world_episode": (np.asarray(batch.episode, dtype=np.int64)
                                   - self._episode_base).astype(np.asarray(batch.episode).dtype),
                 "world_step": batch.step}
        for key in ("world_id", "world_episode", "world_step"):
            infos["_" + key] = self._masks.copy()
        return self._decode(batch, self._obs), infos

    def _describe(self):
        return "num_envs=%d" % self.num_envs
