"""The client's compiled parts (client/python/native/), loaded with ctypes when present: the
ROW_RUNS decoder, which also unpacks PACKED_BITS frames and finds their runs
(RowRuns.from_packed), the ROW_DELTA decoder (FrameCache.take, frame_cache.py) and the Batch
reply reader (ObservationBatch.from_reply).

The build puts libpong_client_native.so in this package's folder. It is loaded at import
unless the environment sets PONG_CLIENT_NATIVE=0; `library` is then the loaded library, else
None and `reason` says why (the variable, or the loader's error for a missing or broken file).
row_runs.py and frames.py use it when it is not None and numpy otherwise, observation_batch.py
when it is not None and pong_pb2 otherwise: each pair gives the same arrays and the same errors
for every input (tests/python/test_frames.py and test_vector_env.py check it).

ctypes, not an extension module: it needs no Python headers (python3-dev) to build, and the
library has no tie to one Python version.
"""

import ctypes
import os

ENVIRONMENT = "PONG_CLIENT_NATIVE"
PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), "libpong_client_native.so")


class Error(ctypes.Structure):
    """PongRowRunsError (native/row_runs_decoder.h)."""

    _fields_ = [("fault", ctypes.c_int32), ("frame", ctypes.c_int64), ("size", ctypes.c_int64),
                ("row", ctypes.c_int64), ("run", ctypes.c_int64), ("x", ctypes.c_int64)]


class RowDeltaBatch(ctypes.Structure):
    """PongRowDeltaBatch (native/row_delta.h)."""

    _fields_ = [("data", ctypes.c_void_p), ("sizes", ctypes.c_void_p), ("kinds", ctypes.c_void_p),
                ("widths", ctypes.c_void_p), ("heights", ctypes.c_void_p),
                ("numbers", ctypes.c_void_p), ("count", ctypes.c_int64)]


class RowDeltaHeld(ctypes.Structure):
    """PongRowDeltaHeld (native/row_delta.h)."""

    _fields_ = [("data", ctypes.c_void_p), ("sizes", ctypes.c_void_p), ("runs", ctypes.c_void_p),
                ("numbers", ctypes.c_void_p), ("bytes", ctypes.c_int64)]


# PongRowRunsFault values, and ROW_DELTA's kPongRowDeltaPastHeight (native/row_delta.h).
TOO_SHORT, VARINT_TRUNCATED, VARINT_TOO_LONG, ENDS_INSIDE_ROW, TRAILING_BYTES, ZERO_LENGTH, \
    PAST_WIDTH, PAST_HEIGHT = range(1, 9)


def _load():
    if os.environ.get(ENVIRONMENT) == "0":
        return None, "%s=0 in the environment" % ENVIRONMENT
    try:
        library = ctypes.CDLL(PATH)
    except OSError as error:
        return None, str(error)
    pointer, i64, i32 = ctypes.c_void_p, ctypes.c_int64, ctypes.c_int32
    library.PongRowRunsCheck.argtypes = (pointer, pointer, i64, i32, i32, pointer,
                                         ctypes.POINTER(Error))
    library.PongRowRunsCheck.restype = i32
    library.PongRowRunsRuns.argtypes = (pointer, i64, i32, pointer, pointer, pointer)
    library.PongRowRunsRuns.restype = None
    for writer in (library.PongRowRunsPixels, library.PongRowRunsPacked, library.PongPackedPixels,
                   library.PongPackedRunsCount):
        writer.argtypes = (pointer, i64, i32, i32, pointer)
        writer.restype = None
    library.PongPackedRuns.argtypes = (pointer, i64, i32, i32, pointer, pointer, pointer)
    library.PongPackedRuns.restype = None
    library.PongRowDeltaTake.argtypes = (ctypes.POINTER(RowDeltaBatch), i32, i32, pointer,
                                         pointer, pointer, ctypes.POINTER(Error))
    library.PongRowDeltaTake.restype = i64
    library.PongRowDeltaSplice.argtypes = (ctypes.POINTER(RowDeltaBatch), i32, i32,
                                           ctypes.POINTER(RowDeltaHeld),
                                           ctypes.POINTER(RowDeltaHeld), pointer,
                                           ctypes.POINTER(Error))
    library.PongRowDeltaSplice.restype = i64
    library.PongBatchReplyRead.argtypes = (pointer, i64, ctypes.c_uint64, i64, pointer, pointer,
                                           pointer)
    library.PongBatchReplyRead.restype = i64
    return library, None


library, reason = _load()
