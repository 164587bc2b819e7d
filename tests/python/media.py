"""Just enough PNG and AVI reading (standard library + numpy) to check pong-view's
recordings without OpenCV or Pillow in Python."""

import struct
import zlib

import numpy as np


def read_png(path):
    """An 8-bit grayscale or RGB(A), non-interlaced PNG as a uint8 array (h, w[, c])."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "%s is not a PNG" % path
    pos, idat, header = 8, [], None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        crc = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0]
        assert zlib.crc32(kind + body) == crc, "bad CRC in %s" % path
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        pos += 12 + length
    width, height, depth, color, _, _, interlace = header
    assert depth == 8 and interlace == 0, "unsupported PNG %s" % (header,)
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[color]
    raw = zlib.decompress(b"".join(idat))
    stride = width * channels
    out = np.zeros((height, stride), dtype=np.int32)
    previous = np.zeros(stride, dtype=np.int32)
    for y in range(height):
        line = raw[y * (stride + 1):(y + 1) * (stride + 1)]
        kind, row = line[0], np.frombuffer(line[1:], dtype=np.uint8).astype(np.int32)
        if kind == 0:
            current = row
        elif kind == 2:
            current = (row + previous) & 255
        else:  # sub, average and Paeth depend on the pixel to the left: go byte by byte
            current = np.zeros(stride, dtype=np.int32)
            for x in range(stride):
                left = current[x - channels] if x >= channels else 0
                up = previous[x]
                up_left = previous[x - channels] if x >= channels else 0
                if kind == 1:
                    predictor = left
                elif kind == 3:
                    predictor = (left + up) // 2
                else:
                    p = left + up - up_left
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - up_left)
                    predictor = left if pa <= pb and pa <= pc else (up if pb <= pc else up_left)
                current[x] = (row[x] + predictor) & 255
        out[y] = current
        previous = current
    image = out.astype(np.uint8)
    return image if channels == 1 else image.reshape(height, width, channels)


def avi_frame_count(path):
    """(frames declared in the AVI main header, video chunks present in the movi list)."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:4] == b"RIFF" and data[8:12] == b"AVI ", "%s is not an AVI" % path
    avih = data.find(b"avih")
    assert avih > 0, "no AVI main header"
    declared = struct.unpack("<I", data[avih + 8 + 16:avih + 8 + 20])[0]
    movi = data.find(b"movi")
    chunks, pos = 0, movi + 4
    while pos + 8 <= len(data):
        kind, size = struct.unpack("<4sI", data[pos:pos + 8])
        if kind == b"idx1" or kind == b"LIST" or kind == b"RIFF":
            break
        if kind.endswith(b"dc") or kind.endswith(b"db"):
            chunks += 1
        pos += 8 + size + (size & 1)
    return declared, chunks
