"""Decoding of pong.v1 frames into numpy arrays."""

import numpy as np

from pong.v1 import pong_pb2

from .errors import PongError


def decode_frame(frame):
    """Returns a pong.v1.Frame as a new numpy uint8 array of shape (height, width) of 0/1.

    PACKED_BITS (the default; also FRAME_ENCODING_UNSPECIFIED) is unpacked most significant
    bit first, row-major, exactly as numpy.packbits would have packed it; BYTES is copied.
    Raises PongError when the data size does not match width x height for the encoding.
    """
    width, height = frame.width, frame.height
    pixels = width * height
    data = np.frombuffer(frame.data, dtype=np.uint8)
    encoding = frame.encoding
    if encoding in (pong_pb2.FRAME_ENCODING_PACKED_BITS, pong_pb2.FRAME_ENCODING_UNSPECIFIED):
        if data.size != (pixels + 7) // 8:
            raise PongError(
                "bad frame: %d x %d PACKED_BITS needs %d bytes, got %d"
                % (width, height, (pixels + 7) // 8, data.size))
        return np.unpackbits(data, count=pixels).reshape(height, width)
    if encoding == pong_pb2.FRAME_ENCODING_BYTES:
        if data.size != pixels:
            raise PongError("bad frame: %d x %d BYTES needs %d bytes, got %d"
                            % (width, height, pixels, data.size))
        return data.reshape(height, width).copy()
    raise PongError("bad frame: unknown encoding %d" % encoding)
