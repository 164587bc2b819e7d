"""pong_client: a Python client for the Pong world service (pong.v1 over ZeroMQ).

PongEnv is the Gymnasium-style environment and PongVectorEnv many worlds behind Gymnasium's
vector API; Client is the low-level connection; StreamSubscriber reads a server's frame
stream. Build the project and put <build>/python on
PYTHONPATH (it holds this package and the generated pong.v1 messages).
"""

from .client import (DEFAULT_ENDPOINT, DEFAULT_STREAM_ENDPOINT, Client, StreamSubscriber,
                     make_config, reset_item, serialize_batch, step_item)
from .env import ACTION_NAMES, DOWN, STEADY, UP, WIRE_ACTIONS, PongEnv
from .errors import FrameError, PongError, PongTimeout
from .frames import decode_batch, decode_batch_runs, decode_frame, decode_frames, decode_runs
from .obs_type import OBS_TYPES
from .observation_batch import ObservationBatch
from .row_runs import RowRuns
from .spaces import Box, Discrete, MultiDiscrete, RowRunsSpace
from .vector_env import AutoresetMode, PongVectorEnv

__all__ = [
    "ACTION_NAMES", "AutoresetMode", "Box", "Client", "DEFAULT_ENDPOINT",
    "DEFAULT_STREAM_ENDPOINT", "DOWN", "Discrete", "FrameError", "MultiDiscrete", "OBS_TYPES",
    "ObservationBatch", "PongEnv", "PongError", "PongTimeout", "PongVectorEnv", "RowRuns",
    "RowRunsSpace", "STEADY", "StreamSubscriber", "UP", "WIRE_ACTIONS", "decode_batch",
    "decode_batch_runs", "decode_frame", "decode_frames", "decode_runs", "make_config",
    "reset_item", "serialize_batch", "step_item",
]
