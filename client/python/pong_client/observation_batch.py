"""ObservationBatch: the observations of many worlds as arrays, one entry per world.

Client.run_serialized_batches and run_observation_batch return one, PongVectorEnv reads its
observations, rewards, flags and infos from it, and frames.decode_batch decodes its frames
with a fixed number of numpy calls for the whole batch.
"""

import numpy as np


class ObservationBatch:
    """The pong_pb2.Observation fields of a batch's items, in item order: world_id (uint64),
    reward (float64), terminated and truncated (bool), episode and step (int64); their
    frames' width, height and encoding (int64); datas, the list of their data (bytes), and
    data_size (int64) their sizes."""

    __slots__ = ("world_id", "reward", "terminated", "truncated", "episode", "step", "width",
                 "height", "encoding", "datas", "data_size")

    def __init__(self, **fields):
        for name in self.__slots__:
            setattr(self, name, fields[name])

    def __len__(self):
        return self.world_id.size

    @classmethod
    def from_observations(cls, observations):
        """The batch of a sequence of pong_pb2.Observation (each read once, field by
        field)."""
        frames = [o.frame for o in observations]
        datas = [frame.data for frame in frames]
        world_id, reward, terminated, truncated, episode, step = zip(
            *[(o.world_id, o.reward, o.terminated, o.truncated, o.episode, o.step)
              for o in observations]) if observations else ((),) * 6
        width, height, encoding = zip(*[(f.width, f.height, f.encoding) for f in frames]) \
            if frames else ((),) * 3
        return cls(world_id=np.array(world_id, dtype=np.uint64),
                   reward=np.array(reward, dtype=np.float64),
                   terminated=np.array(terminated, dtype=bool),
                   truncated=np.array(truncated, dtype=bool),
                   episode=np.array(episode, dtype=np.int64),
                   step=np.array(step, dtype=np.int64),
                   width=np.array(width, dtype=np.int64),
                   height=np.array(height, dtype=np.int64),
                   encoding=np.array(encoding, dtype=np.int64),
                   datas=datas, data_size=np.array([len(data) for data in datas], dtype=np.int64))

    @classmethod
    def concatenate(cls, batches):
        """One batch of the items of `batches`, in order."""
        if len(batches) == 1:
            return batches[0]
        return cls(datas=[data for b in batches for data in b.datas],
                   **{name: np.concatenate([getattr(b, name) for b in batches])
                      for name in cls.__slots__ if name != "datas"})
