"""ObservationBatch: the observations of many worlds as arrays, one entry per world.

Client.run_serialized_batches and run_observation_batch return one, PongVectorEnv reads its
observations, rewards, flags and infos from it, and frames.decode_batch decodes its frames
with a fixed number of numpy calls for the whole batch.

A Batch reply whose every item is an Observation is read into one by the compiled reader
(from_reply, native/batch_reply.h) with no Python step per item; any other reply, or every
reply without the compiled library, is parsed by pong_pb2 and read by from_observations.
"""

import numpy as np

from . import _native

# The rows of PongBatchReplyRead's `values` (native/batch_reply.h), 8 bytes a value, and their
# dtypes.
_VALUES = (("world_id", np.uint64), ("reward", np.float64), ("episode", np.int64),
           ("step", np.int64), ("width", np.int64), ("height", np.int64), ("encoding", np.int64),
           ("data_size", np.int64), ("number", np.uint64))


class ObservationBatch:
    """The pong_pb2.Observation fields of a batch's items, in item order: world_id (uint64),
    reward (float64), terminated and truncated (bool), episode and step (int64); their
    frames' width, height and encoding (int64); data, their data back to back (a uint8 array),
    and data_size (int64) their sizes; number (uint64), the frames' Frame.number (0 but on a
    ROW_DELTA world)."""

    __slots__ = ("world_id", "reward", "terminated", "truncated", "episode", "step", "width",
                 "height", "encoding", "data", "data_size", "number")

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
        width, height, encoding, number = zip(
            *[(f.width, f.height, f.encoding, f.number) for f in frames]) if frames else ((),) * 4
        return cls(world_id=np.array(world_id, dtype=np.uint64),
                   reward=np.array(reward, dtype=np.float64),
                   terminated=np.array(terminated, dtype=bool),
                   truncated=np.array(truncated, dtype=bool),
                   episode=np.array(episode, dtype=np.int64),
                   step=np.array(step, dtype=np.int64),
                   width=np.array(width, dtype=np.int64),
                   height=np.array(height, dtype=np.int64),
                   encoding=np.array(encoding, dtype=np.int64),
                   data=np.frombuffer(b"".join(datas), dtype=np.uint8),
                   data_size=np.array([len(data) for data in datas], dtype=np.int64),
                   number=np.array(number, dtype=np.uint64))

    @classmethod
    def from_reply(cls, reply, request_id, count):
        """The batch of `reply` (a buffer holding a serialized pong_pb2.Response) when it
        answers request `request_id`, a Batch of `count` items, with an Observation for every
        item, read by the compiled reader; None when it is any other reply (an error, an
        item's error, another id or count, a malformed message) or the library is absent:
        pong_pb2 then reads it and names what is wrong."""
        if _native.library is None:
            return None
        reply = np.frombuffer(reply, dtype=np.uint8)
        values = np.empty((len(_VALUES), count), dtype=np.uint64)
        flags = np.empty((2, count), dtype=bool)
        data = np.empty(reply.size, dtype=np.uint8)
        written = _native.library.PongBatchReplyRead(reply.ctypes.data, reply.size, request_id,
                                                     count, values.ctypes.data,
                                                     flags.ctypes.data, data.ctypes.data)
        if written < 0:
            return None
        return cls(terminated=flags[0], truncated=flags[1], data=data[:written],
                   **{name: row.view(dtype) for (name, dtype), row in zip(_VALUES, values)})

    @classmethod
    def concatenate(cls, batches):
        """One batch of the items of `batches`, in order."""
        if len(batches) == 1:
            return batches[0]
        return cls(**{name: np.concatenate([getattr(b, name) for b in batches])
                      for name in cls.__slots__})
