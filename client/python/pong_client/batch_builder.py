"""BatchBuilder: the serialized Batch requests that step each of a fixed list of worlds with
its action, or reset it, built with a few numpy calls whatever the number of worlds.

Each world's step item and reset item, framed as Batch.items entries, lie side by side in one
byte table; a batch is the table with each step's action byte set, keeping of each world the
step or the reset. The action byte's place is found by serializing a step with two different
actions, so the layout is protobuf's own.
"""

import numpy as np

from pong.v1 import pong_pb2

from .client import reset_item, serialize_batch, step_item


class BatchBuilder:
    """Batches over `world_ids` in order, split into parts of at most `limit` items (the
    server's max_batch_items)."""

    def __init__(self, world_ids, limit):
        self._parts = [(begin, _Part(world_ids[begin:begin + limit]))
                       for begin in range(0, len(world_ids), limit)]

    def build(self, actions, resets):
        """[(serialized pong_pb2.Batch, item count)] of each part: world i stepped with the
        wire action actions[i] (a uint8 array of pong_pb2.Action values), or reset (without
        a new seed) where resets[i] (a bool array)."""
        return [part.build(actions[begin:begin + part.count], resets[begin:begin + part.count])
                for begin, part in self._parts]


class _Part:
    """One Batch request's worth of worlds."""

    def __init__(self, world_ids):
        tables, owners, reset_bytes, action_at = [], [], [], []
        size = 0
        for index, world_id in enumerate(world_ids):
            up, down = (serialize_batch([step_item(world_id, action).SerializeToString()])
                        for action in (pong_pb2.ACTION_UP, pong_pb2.ACTION_DOWN))
            reset = serialize_batch([reset_item(world_id).SerializeToString()])
            differs = [i for i, (a, b) in enumerate(zip(up, down)) if a != b]
            if len(up) != len(down) or len(differs) != 1:
                raise RuntimeError("a step's action is not one byte of its serialization")
            action_at.append(size + differs[0])
            tables.append(up + reset)
            owners.append(np.full(len(up) + len(reset), index))
            reset_bytes.append(np.arange(len(up) + len(reset)) >= len(up))
            size += len(up) + len(reset)
        self._table = np.frombuffer(b"".join(tables), dtype=np.uint8).copy()
        self._owner = np.concatenate(owners)
        self._is_reset = np.concatenate(reset_bytes)
        self._action_at = np.array(action_at, dtype=np.int64)
        self.count = len(world_ids)

    def build(self, actions, resets):
        """(serialized Batch, item count) as BatchBuilder.build for this part's worlds."""
        self._table[self._action_at] = actions
        return self._table[self._is_reset == resets[self._owner]].tobytes(), actions.size
