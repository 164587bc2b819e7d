"""pong_client.datasets: episodes as Minari-layout datasets (docs/DATASETS.md), read and written
with h5py (Debian's python3-h5py), without the minari package.

The layout is the dataset standard of Minari 0.5.3 (MINARI_VERSION)::

    <root>/<dataset_id>/metadata.json          dataset_id, total_episodes, total_steps, spaces
    <root>/<dataset_id>/data/main_data.hdf5    one group episode_<i> per episode:
        observations  (T + 1, 200, 300) uint8 0/1, or (T + 1, 7500) uint8 packed bits
        actions (T,) int64   rewards (T,) float64   terminations, truncations (T,) bool
        infos/world_step, infos/world_episode (T + 1,) int64
        infos/objects/..., infos/qualitative, infos/truth/...: what the agent perceived, the
            ground truth (docs/DATASETS.md "Infos"); episode.infos is a nested dict
        attributes id, total_steps, seed (a seeded reset's), rewards_*, and the world's origin

Reading::

    dataset = pong_client.datasets.load_dataset("pong/bootstrap-full-v0", root="datasets")
    for episode in dataset.iterate_episodes():
        episode.observations, episode.actions, episode.rewards  # numpy arrays

Recording any Python agent: RecordEpisodes(PongEnv(...), root) and
RecordVectorEpisodes(PongVectorEnv(...), root) pass every call through and write each episode
when it ends. The bootstrap agent (bootstrap-agent train --record-dataset) and pong-record (any
world on a server's stream) write the same layout from C++.

Every error reading a file is a DatasetError naming the file and, for an episode, the episode.
"""

import json
import math
import os
import pathlib

import numpy as np

MINARI_VERSION = "0.5.3"
MAIN_DATA_FILE = "main_data.hdf5"
METADATA_FILE = "metadata.json"
OBSERVATION_FORMATS = ("pixels", "packed")
GZIP_LEVEL = 4
# Frames per chunk of `observations` (about 480 KB of pixels) and rows per chunk of the rest.
_FRAME_CHUNK_ROWS = 8
_STEP_CHUNK_ROWS = 1024


class DatasetError(Exception):
    """A dataset that does not read: missing, truncated or corrupt. The message names the
    file and, when it is one episode's fault, the episode."""


def _h5py():
    try:
        import h5py
    except ImportError as error:  # pragma: no cover - h5py is a dependency on Debian
        raise DatasetError("pong_client.datasets needs h5py: apt-get install python3-h5py "
                           "(%s)" % error) from error
    return h5py


def default_root():
    """Minari's root: $MINARI_DATASETS_PATH, else ~/.minari/datasets."""
    return os.environ.get("MINARI_DATASETS_PATH",
                          os.path.join(os.path.expanduser("~"), ".minari", "datasets"))


class EpisodeData:
    """One episode, Minari's EpisodeData fields by name: id, observations (T + 1 rows),
    actions, rewards, terminations, truncations (T rows each), infos (a dict of arrays with
    T + 1 rows); besides them seed (the reset's, or None), total_steps and attrs (every
    attribute of the episode's group)."""

    __slots__ = ("id", "observations", "actions", "rewards", "terminations", "truncations",
                 "infos", "seed", "attrs")

    def __init__(self, id, observations, actions, rewards, terminations, truncations, infos,
                 seed=None, attrs=None):
        self.id = id
        self.observations = observations
        self.actions = actions
        self.rewards = rewards
        self.terminations = terminations
        self.truncations = truncations
        self.infos = infos
        self.seed = seed
        self.attrs = attrs or {}

    @property
    def total_steps(self):
        return len(self.rewards)

    def __len__(self):
        return len(self.rewards)

    def __repr__(self):
        return ("EpisodeData(id=%d, total_steps=%d, observations=ndarray of shape %s)"
                % (self.id, len(self), self.observations.shape))


# What each required dataset of an episode is: (dtype kind, rows: steps or steps + 1).
_FIELDS = {
    "actions": ("i", 0),
    "rewards": ("f", 0),
    "terminations": ("b", 0),
    "truncations": ("b", 0),
}


class Dataset:
    """A dataset directory <root>/<dataset_id>, opened for reading.

    Attributes: path, metadata (metadata.json as a dict), dataset_id, total_episodes,
    total_steps, observation_format ("pixels" or "packed"), frame_shape (height, width),
    observation_space and action_space (pong_client.spaces Box and Discrete),
    episode_indices.
    """

    def __init__(self, path):
        self.path = pathlib.Path(path)
        metadata_path = self.path / METADATA_FILE
        try:
            with open(metadata_path) as f:
                self.metadata = json.load(f)
        except FileNotFoundError:
            raise DatasetError("%s does not exist: give a dataset directory "
                               "<root>/<dataset_id>" % metadata_path) from None
        except ValueError as error:
            raise DatasetError("%s is not JSON: %s" % (metadata_path, error)) from None
        try:
            self.dataset_id = self.metadata["dataset_id"]
            pong = self.metadata["pong"]
            self.observation_format = pong["observation_format"]
            self.frame_shape = (int(pong["frame_height"]), int(pong["frame_width"]))
            observation_space = json.loads(self.metadata["observation_space"])
            action_space = json.loads(self.metadata["action_space"])
        except (KeyError, TypeError, ValueError) as error:
            raise DatasetError("%s lacks a field of a Pong dataset: %r" % (metadata_path, error))
        from .spaces import Box, Discrete
        self.observation_space = Box(np.array(observation_space["low"], np.uint8),
                                     np.array(observation_space["high"], np.uint8),
                                     observation_space["shape"], observation_space["dtype"])
        self.action_space = Discrete(action_space["n"], start=action_space.get("start", 0))
        self.file_path = self.path / "data" / MAIN_DATA_FILE
        h5py = _h5py()
        try:
            with h5py.File(self.file_path, "r") as f:
                names = [name for name in f.keys() if name.startswith("episode_")]
        except FileNotFoundError:
            raise DatasetError("%s does not exist" % self.file_path) from None
        except OSError as error:
            raise DatasetError("%s does not open as HDF5 (truncated or corrupt): %s"
                               % (self.file_path, error)) from None
        ids = []
        for name in names:
            suffix = name[len("episode_"):]
            if not suffix.isdigit():
                raise DatasetError("%s: group %r is not episode_<number>" % (self.file_path, name))
            ids.append(int(suffix))
        self.episode_indices = np.array(sorted(ids), dtype=np.int64)
        self.total_episodes = len(ids)
        self.total_steps = int(self.metadata.get("total_steps", 0))

    def __len__(self):
        return self.total_episodes

    def __getitem__(self, index):
        return next(iter(self.iterate_episodes([index])))

    def iterate_episodes(self, episode_indices=None):
        """The episodes `episode_indices` (default all, in id order) as EpisodeData; the file
        is open while the iteration runs."""
        indices = self.episode_indices if episode_indices is None else episode_indices
        h5py = _h5py()
        try:
            f = h5py.File(self.file_path, "r")
        except OSError as error:
            raise DatasetError("%s does not open as HDF5 (truncated or corrupt): %s"
                               % (self.file_path, error)) from None
        with f:
            for index in indices:
                yield self._read_episode(f, int(index))

    def _read_episode(self, f, index):
        name = "episode_%d" % index
        where = "%s: %s" % (self.file_path, name)
        if name not in f:
            raise DatasetError("%s does not exist (%d episodes)" % (where, self.total_episodes))
        try:
            group = f[name]
            attrs = {key: _plain(value) for key, value in group.attrs.items()}
            steps = int(attrs["total_steps"])
            data = {}
            for field, (kind, extra) in _FIELDS.items():
                data[field] = _column(group, field, kind, steps + extra, where)
            observations = group["observations"][()]
            infos = _infos(group["infos"]) if "infos" in group else {}
        except DatasetError:
            raise
        except KeyError as error:
            raise DatasetError("%s: missing or corrupt: %s" % (where, error)) from None
        except (OSError, RuntimeError, ValueError) as error:
            raise DatasetError("%s: does not read (truncated or corrupt): %s"
                               % (where, error)) from None
        expected = (steps + 1,) + tuple(self.observation_space.shape)
        if observations.shape != expected or observations.dtype != np.uint8:
            raise DatasetError("%s: observations are %s %s; expected uint8 %s"
                               % (where, observations.dtype, observations.shape, expected))
        seed = attrs.get("seed")
        return EpisodeData(id=index, observations=observations, infos=infos,
                           seed=None if seed is None else int(seed), attrs=attrs, **data)


def _infos(group):
    """An infos/ group as a nested dict of numpy arrays (a sub-group is a dict), as Minari's
    EpisodeData.infos."""
    h5py = _h5py()
    return {key: _infos(value) if isinstance(value, h5py.Group) else value[()]
            for key, value in group.items()}


def _flat_infos(infos, prefix=""):
    """(path, array) of a nested dict of infos, "a/b" for infos["a"]["b"]."""
    for key, value in infos.items():
        if isinstance(value, dict):
            yield from _flat_infos(value, prefix + key + "/")
        else:
            yield prefix + key, value


def _plain(value):
    """An attribute as a Python value (numpy scalars to int/float, bytes to str)."""
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _column(group, field, kind, rows, where):
    if field not in group:
        raise DatasetError("%s: dataset %r is missing" % (where, field))
    value = group[field][()]
    if value.shape != (rows,) or value.dtype.kind != kind:
        raise DatasetError("%s: %s is %s %s; expected (%d,) of kind %r"
                           % (where, field, value.dtype, value.shape, rows, kind))
    return value


def load_dataset(dataset_id, root=None):
    """The dataset `dataset_id` under `root` (default: default_root())."""
    return Dataset(pathlib.Path(root or default_root()) / dataset_id)


# Writing -------------------------------------------------------------------------------------


def _space_json(observation_format, height, width):
    if observation_format == "pixels":
        shape, high = [height, width], 1
        low_list = [[0] * width for _ in range(height)]
        high_list = [[high] * width for _ in range(height)]
    else:
        n = (height * width + 7) // 8
        shape, low_list, high_list = [n], [0] * n, [255] * n
    return json.dumps({"type": "Box", "dtype": "uint8", "shape": shape, "low": low_list,
                       "high": high_list})


def _env_spec_json():
    return json.dumps({"id": "pong_client/Pong-v1", "entry_point": "pong_client.env:PongEnv",
                       "reward_threshold": None, "nondeterministic": False,
                       "max_episode_steps": None, "order_enforce": True,
                       "disable_env_checker": True, "kwargs": {}, "additional_wrappers": [],
                       "vector_entry_point": "pong_client.vector_env:PongVectorEnv"})


class DatasetWriter:
    """Writes <root>/<dataset_id>/ in the layout above, one episode at a time, each flushed
    to disk (and metadata.json replaced) as it is written: a recording killed mid-episode
    leaves its finished episodes readable. Fails if the dataset exists."""

    def __init__(self, root, dataset_id, height=200, width=300, observations="pixels",
                 algorithm_name="python", author="", recorded_by="pong_client.datasets"):
        if observations not in OBSERVATION_FORMATS:
            raise ValueError("observations must be one of %s, got %r"
                             % (", ".join(OBSERVATION_FORMATS), observations))
        self.directory = pathlib.Path(root) / dataset_id
        self.observation_format = observations
        self.height, self.width = int(height), int(width)
        main = self.directory / "data" / MAIN_DATA_FILE
        if main.exists() or (self.directory / METADATA_FILE).exists():
            raise FileExistsError("dataset %s exists already: choose another dataset id or "
                                  "remove it" % self.directory)
        main.parent.mkdir(parents=True, exist_ok=True)
        self._file = _h5py().File(main, "x")
        self.total_episodes = 0
        self.total_steps = 0
        self._metadata = {
            "dataset_id": dataset_id, "total_episodes": 0, "total_steps": 0,
            "data_format": "hdf5", "jpeg_encoding": False,
            "observation_space": _space_json(observations, self.height, self.width),
            "action_space": json.dumps({"type": "Discrete", "dtype": "int64", "start": 0,
                                        "n": 3}),
            "env_spec": _env_spec_json(), "algorithm_name": algorithm_name,
            "author": [author] if author else [], "author_email": [],
            "code_permalink": "https://github.com/pixels-to-policies/pixels-to-policies",
            "minari_version": MINARI_VERSION, "requirements": ["pong_client"],
            "pong": {"observation_format": observations, "frame_width": self.width,
                     "frame_height": self.height, "recorded_by": recorded_by,
                     "gzip_level": GZIP_LEVEL},
        }
        self._write_metadata()

    def write_episode(self, frames, actions, rewards, terminations, truncations, world_steps,
                      world_episode, world_key, world_seed, world_config="{}", seed=None,
                      cut_short=False, replayable=True, unit=0, infos=None, attrs=None):
        """Writes one episode: `frames` (T + 1, height, width) 0/1 pixels, the step columns
        (T each), world_steps (T + 1) and the world's origin; `infos` more (T + 1)-row
        arrays, `attrs` more attributes."""
        frames = np.asarray(frames, dtype=np.uint8)
        steps = len(actions)
        if frames.shape != (steps + 1, self.height, self.width):
            raise ValueError("frames are %s; expected %s"
                             % (frames.shape, (steps + 1, self.height, self.width)))
        truncations = np.array(truncations, dtype=bool)
        if cut_short and steps:
            truncations[-1] = True
        group = self._file.create_group("episode_%d" % self.total_episodes)
        rewards = np.asarray(rewards, dtype=np.float64)
        group.attrs["id"] = np.int64(self.total_episodes)
        group.attrs["total_steps"] = np.int64(steps)
        if seed is not None:
            group.attrs["seed"] = np.uint64(seed)
        if steps:
            group.attrs["rewards_sum"] = float(rewards.sum())
            group.attrs["rewards_mean"] = float(rewards.mean())
            group.attrs["rewards_std"] = float(rewards.std())
            group.attrs["rewards_max"] = float(rewards.max())
            group.attrs["rewards_min"] = float(rewards.min())
        group.attrs["world_key"] = str(world_key)
        group.attrs["world_seed"] = np.uint64(world_seed)
        group.attrs["world_config"] = str(world_config)
        group.attrs["replayable"] = np.int64(1 if replayable else 0)
        group.attrs["unit"] = np.int64(unit)
        group.attrs["world_episode"] = np.int64(world_episode)
        group.attrs["cut_short"] = np.int64(1 if cut_short else 0)
        for key, value in (attrs or {}).items():
            group.attrs[key] = value
        if self.observation_format == "pixels":
            stored, chunk = frames, (_FRAME_CHUNK_ROWS, self.height, self.width)
        else:
            stored = np.packbits(frames.reshape(steps + 1, -1), axis=1)
            chunk = (_FRAME_CHUNK_ROWS * 8, stored.shape[1])
        self._dataset(group, "observations", stored, chunk)
        self._dataset(group, "actions", np.asarray(actions, dtype=np.int64))
        self._dataset(group, "rewards", rewards)
        self._dataset(group, "terminations", np.asarray(terminations, dtype=bool))
        self._dataset(group, "truncations", truncations)
        info_group = group.create_group("infos")
        columns = {"world_step": np.asarray(world_steps, dtype=np.int64),
                   "world_episode": np.full(steps + 1, world_episode, dtype=np.int64)}
        columns.update(infos or {})
        for key, value in _flat_infos(columns):
            self._dataset(info_group, key, np.asarray(value))
        self._file.flush()
        self.total_episodes += 1
        self.total_steps += steps
        self._write_metadata()

    def _dataset(self, group, name, data, chunk=None):
        rows = max(1, min(len(data), (chunk or (_STEP_CHUNK_ROWS,))[0]))
        chunks = (rows,) + tuple(chunk[1:] if chunk else data.shape[1:])
        group.create_dataset(name, data=data, chunks=chunks, maxshape=(None,) + data.shape[1:],
                             compression="gzip", compression_opts=GZIP_LEVEL)

    def _write_metadata(self):
        self._metadata["total_episodes"] = self.total_episodes
        self._metadata["total_steps"] = self.total_steps
        path = self.directory / METADATA_FILE
        temporary = path.with_name(path.name + ".tmp")
        temporary.write_text(json.dumps(self._metadata, indent=2) + "\n")
        os.replace(temporary, path)

    def close(self):
        if self._file is not None:
            self._file.close()
            self._file = None


class _EpisodeBuffer:
    """One world's episode being recorded."""

    def __init__(self, frame, world_episode, world_step, seed):
        self.frames = [frame]
        self.actions, self.rewards, self.terminations, self.truncations = [], [], [], []
        self.world_steps = [world_step]
        self.world_episode = world_episode
        self.seed = seed

    def add(self, action, frame, reward, terminated, truncated, world_step):
        self.actions.append(int(action))
        self.frames.append(frame)
        self.rewards.append(float(reward))
        self.terminations.append(bool(terminated))
        self.truncations.append(bool(truncated))
        self.world_steps.append(int(world_step))

    @property
    def ended(self):
        return bool(self.actions) and (self.terminations[-1] or self.truncations[-1])


def _pixels(obs_type, observation):
    """A 0/1 (height, width) uint8 frame from an observation of `obs_type`."""
    if obs_type.runs:
        return observation.pixels()[0]
    if obs_type.packed:
        return np.unpackbits(observation, count=obs_type.height * obs_type.width).reshape(
            obs_type.height, obs_type.width)
    return np.array(observation, dtype=np.uint8, copy=True)


def _config_json(spec):
    from google.protobuf import json_format
    return json_format.MessageToJson(spec.config, preserving_proto_field_name=True,
                                     indent=None)


class _Recorder:
    def __init__(self, env, root, dataset_id, observations, algorithm_name, author):
        self.env = env
        self._writer = DatasetWriter(root, dataset_id, env._worlds.height, env._worlds.width,
                                     observations, algorithm_name, author,
                                     type(self).__name__)
        specs = env._worlds.specs
        self._origins = [dict(world_key="python-world-%d" % spec.world_id,
                              world_seed=seed, world_config=_config_json(spec))
                         for spec, seed in zip(specs, env._worlds.seeds)]
        self._buffers = [None] * len(specs)

    @property
    def dataset_directory(self):
        return self._writer.directory

    def _finish(self, i):
        buffer, self._buffers[i] = self._buffers[i], None
        if buffer is None:
            return
        self._writer.write_episode(
            np.stack(buffer.frames), buffer.actions, buffer.rewards, buffer.terminations,
            buffer.truncations, buffer.world_steps, buffer.world_episode, seed=buffer.seed,
            cut_short=not buffer.ended, **self._origins[i])

    def close(self, **kwargs):
        """Writes the episodes still open (cut short) and closes the dataset and the env."""
        if self._writer._file is not None:
            for i in range(len(self._buffers)):
                self._finish(i)
            self._writer.close()
        self.env.close(**kwargs)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __getattr__(self, name):
        return getattr(self.env, name)


class RecordEpisodes(_Recorder):
    """Wraps a PongEnv: reset() and step() pass through, and every episode is written to
    <root>/<dataset_id> when it ends (one left open at the next reset() or at close() is
    written cut short, its last step marked truncated). Observations are stored as
    `observations` ("pixels" or "packed") whatever the env's obs_type."""

    def __init__(self, env, root, dataset_id="pong/python-v0", observations="pixels",
                 algorithm_name="python", author=""):
        super().__init__(env, root, dataset_id, observations, algorithm_name, author)

    def reset(self, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._finish(0)
        self._buffers[0] = _EpisodeBuffer(_pixels(self.env._obs_type, obs), self.env.episode,
                                          info["world_step"], seed)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        buffer = self._buffers[0]
        if buffer is not None:
            buffer.add(action, _pixels(self.env._obs_type, obs), reward, terminated, truncated,
                       info["world_step"])
            if terminated or truncated:
                self._finish(0)
        return obs, reward, terminated, truncated, info


class RecordVectorEpisodes(_Recorder):
    """Wraps a PongVectorEnv: every sub-environment's episodes are written as they end
    (several ending on one step in sub-environment order). The step after an episode's end
    resets that world (PongVectorEnv's NEXT_STEP autoreset): its observation starts the
    world's next episode."""

    def __init__(self, env, root, dataset_id="pong/python-vector-v0", observations="pixels",
                 algorithm_name="python", author=""):
        super().__init__(env, root, dataset_id, observations, algorithm_name, author)
        self._ended = np.zeros(env.num_envs, dtype=bool)

    def _frames(self, obs):
        obs_type = self.env._obs_type
        if obs_type.runs:
            return list(obs.pixels())
        if obs_type.packed:
            return list(np.unpackbits(obs, axis=-1, count=obs_type.height * obs_type.width)
                        .reshape(-1, obs_type.height, obs_type.width))
        return list(np.array(obs, dtype=np.uint8, copy=True))

    def reset(self, *, seed=None, options=None):
        obs, infos = self.env.reset(seed=seed, options=options)
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.env.num_envs)]
        else:
            seeds = list(seed)
        for i, frame in enumerate(self._frames(obs)):
            self._finish(i)
            self._buffers[i] = _EpisodeBuffer(frame, int(infos["world_episode"][i]),
                                              int(infos["world_step"][i]), seeds[i])
        self._ended[:] = False
        return obs, infos

    def step(self, actions):
        obs, rewards, terminations, truncations, infos = self.env.step(actions)
        for i, frame in enumerate(self._frames(obs)):
            if self._ended[i]:
                self._buffers[i] = _EpisodeBuffer(frame, int(infos["world_episode"][i]),
                                                  int(infos["world_step"][i]), None)
                continue
            buffer = self._buffers[i]
            if buffer is None:
                continue
            buffer.add(int(np.asarray(actions)[i]), frame, rewards[i], terminations[i],
                       truncations[i], int(infos["world_step"][i]))
            if terminations[i] or truncations[i]:
                self._finish(i)
        self._ended = np.asarray(terminations, dtype=bool) | np.asarray(truncations, dtype=bool)
        return obs, rewards, terminations, truncations, infos


__all__ = ["Dataset", "DatasetError", "DatasetWriter", "EpisodeData", "MINARI_VERSION",
           "RecordEpisodes", "RecordVectorEpisodes", "default_root", "load_dataset"]
