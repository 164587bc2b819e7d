"""BatchBuilder: the serialized Batch requests that step each of a fixed list of worlds with
its action, or reset it, built with a few numpy calls whatever the number of worlds.

Each world's step item, its step item asking the frame whole (Step.full_frame, for a
ROW_DELTA world that holds no frame) and its reset item, framed as Batch.items entries, lie
side by side in one byte table; a batch is the table with each step's action byte set,
keeping of each world one of the three. The action byte's place is found by serializing a
step with two different actions, so the layout is protobuf's own.
"""

import numpy as np

from pong.v1 import pong_pb2

from .client import reset_item, serialize_batch, step_item

# What a batch does with each world: the index of its item in the world's part of the table.
_STEP, _FULL_STEP, _RESET = 0, 1, 2


class BatchBuilder:
    """Batches over `world_ids` in order, split into parts of at most `limit` items (the
    server's max_batch_items)."""

    def __init__(self, world_ids, limit):
        self._parts = [(begin, _Part(world_ids[begin:begin + limit]))
                       for begin in range(0, len(world_ids), limit)]

    def build(self, actions, resets, full_frames=None):
        """[(serialized pong_pb2.Batch, item count)] of each part: world i stepped with the
        wire action actions[i] (a uint8 array of pong_pb2.Action values), or reset (without
        a new seed) where resets[i] (a bool array); a step asks full_frame where
        full_frames[i] (a bool array; None: nowhere)."""
        kinds = np.where(resets, _RESET, _STEP)
        if full_frames is not None:
            kinds[full_frames & ~resets] = _FULL_STEP
        return [part.build(actions[begin:begin + part.count], kinds[begin:begin + part.count])
                for begin, part in self._parts]


class _Part:
    """One Batch request's worth of worlds."""

    def __init__(self, world_ids):
        tables, owners, kinds, action_at = [], [], [], []
        size = 0
        for index, world_id in enumerate(world_ids):
            items = []
            for full_frame in (False, True):
                up, down = (serialize_batch([step_item(world_id, action, full_frame)
                                             .SerializeToString()])
                            for action in (pong_pb2.ACTION_UP, pong_pb2.ACTION_DOWN))
                differs = [i for i, (a, b) in enumerate(zip(up, down)) if a != b]
                if len(up) != len(down) or len(differs) != 1:
                    raise RuntimeError("a step's action is not one byte of its serialization")
                action_at.append(size + sum(map(len, items)) + differs[0])
                items.append(up)
            items.append(serialize_batch([reset_item(world_id).SerializeToString()]))
            tables.extend(items)
            owners.append(np.full(sum(map(len, items)), index))
            kinds.append(np.concatenate([np.full(len(item), kind)
                                         for kind, item in enumerate(items)]))
            size += sum(map(len, items))
        self._table = np.frombuffer(b"".join(tables), dtype=np.uint8).copy()
        self._owner = np.concatenate(owners)
        self._kind = np.concatenate(kinds)
        self._action_at = np.array(action_at, dtype=np.int64).reshape(-1, 2)
        self.count = len(world_ids)

    def build(self, actions, kinds):
        """(serialized Batch, item count) as BatchBuilder.build for this part's worlds, world i
        taking its item kinds[i] (_STEP, _FULL_STEP or _RESET)."""
        self._table[self._action_at] = actions[:, np.newaxis]
        return self._table[self._kind == kinds[self._owner]].tobytes(), actions.size
