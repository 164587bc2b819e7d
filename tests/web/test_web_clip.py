"""A short clip from the page, in a real headless Chromium: "clip" saves the frames kept up to
the one shown as an animated PNG. The file the browser downloads is parsed here (its chunks,
their CRCs, the APNG frame count and timing) and each of its frames, inflated and unpacked,
equals the server's frame of the same episode and step, read by the test from the stream."""

import struct
import time
import zlib

import numpy as np

import pong_client
from pong_client.frames import decode_frame
from pong_client.server_process import ServerProcess

from conftest import WebProcess, binary, wait_for

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def chunks(data):
    """(type, data) of every chunk of a PNG file, each CRC checked."""
    assert data[:8] == PNG_SIGNATURE, "not a PNG file"
    at, out = 8, []
    while at < len(data):
        (length,) = struct.unpack(">I", data[at:at + 4])
        kind, body = data[at + 4:at + 8], data[at + 8:at + 8 + length]
        (crc,) = struct.unpack(">I", data[at + 8 + length:at + 12 + length])
        assert crc == zlib.crc32(kind + body), "bad CRC in chunk %r" % kind
        out.append((kind.decode("ascii"), body))
        at += 12 + length
    assert out[-1][0] == "IEND" and at == len(data)
    return out


def apng_frames(data):
    """The APNG's (width, height, frames as 0/1 arrays, per-frame delays in s, plays)."""
    parts = chunks(data)
    assert parts[0][0] == "IHDR"
    width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", parts[0][1])
    assert (depth, colour, interlace) == (1, 0, 0), "1-bit grayscale, not interlaced"
    actl = [body for kind, body in parts if kind == "acTL"]
    assert len(actl) == 1, "an APNG has one acTL chunk"
    count, plays = struct.unpack(">II", actl[0])
    frames, delays, sequence = [], [], 0
    streams = []
    for kind, body in parts:
        if kind == "fcTL":
            seq, w, h, x, y, num, den, _, _ = struct.unpack(">IIIIIHHBB", body)
            assert seq == sequence and (w, h, x, y) == (width, height, 0, 0)
            sequence += 1
            delays.append(num / (den or 100))
            streams.append(b"")
        elif kind == "IDAT":
            streams[-1] += body
        elif kind == "fdAT":
            (seq,) = struct.unpack(">I", body[:4])
            assert seq == sequence
            sequence += 1
            streams[-1] += body[4:]
    row = (width + 7) // 8
    for stream in streams:
        raw = np.frombuffer(zlib.decompress(stream), dtype=np.uint8).reshape(height, row + 1)
        assert not raw[:, 0].any(), "filter 0 on every row"
        frames.append(np.unpackbits(raw[:, 1:], axis=1)[:, :width])
    assert len(frames) == count == len(delays)
    return width, height, frames, delays, plays


def test_a_clip_is_an_animated_png_of_the_servers_frames(browser, tmp_path):
    downloads = tmp_path / "downloads"
    downloads.mkdir()
    browser.execute_cdp_cmd("Page.setDownloadBehavior",
                            {"behavior": "allow", "downloadPath": str(downloads)})
    with ServerProcess(binary("PONG_SERVER"), []) as server:
        web = WebProcess(server)
        try:
            with pong_client.Client(server.endpoint) as client:
                world = client.create_world({}, seed=9, tick_rate_hz=60.0).world_id
                stream = pong_client.StreamSubscriber(server.stream_endpoint, world)
                try:
                    browser.get(web.url + "?world=%d" % world)
                    served = {}
                    # 80 frames in the page's history, then pause: the frame shown stays.
                    deadline = time.monotonic() + 60
                    while browser.execute_script(
                            "const t = window.pongWeb.tiles.get('0/' + arguments[0]);"
                            "return t ? t.history.length : 0;", str(world)) < 80:
                        assert time.monotonic() < deadline, "the page kept no 80 frames"
                        got = stream.next(100)
                        if got:
                            o = got[1].observation
                            served[(o.episode, o.step)] = decode_frame(o.frame)
                    browser.find_element("css selector", ".tile .pause").click()
                    browser.execute_script(
                        "const s = document.querySelector('.tile .clip-frames');"
                        "s.value = '60'; s.dispatchEvent(new Event('change'));")
                    browser.find_element("css selector", ".tile .clip").click()
                    clip = wait_for(lambda: browser.execute_script(
                        "return window.pongWeb.lastClip || null;"), "the clip to be made")
                    path = downloads / clip["name"]
                    wait_for(lambda: path.exists() and path.stat().st_size == clip["bytes"],
                             "the browser to save %s" % path)
                    steps = clip["steps"]  # the episode and step of each frame, in order
                    # The stream's frames up to the clip's last, queued for the test meanwhile.
                    deadline = time.monotonic() + 20
                    while tuple(steps[-1]) not in served and time.monotonic() < deadline:
                        got = stream.next(100)
                        if got:
                            o = got[1].observation
                            served[(o.episode, o.step)] = decode_frame(o.frame)
                finally:
                    stream.close()
        finally:
            web.close()
    assert clip["frames"] == 60 and clip["fps"] == 60
    width, height, frames, delays, plays = apng_frames(path.read_bytes())
    assert (width, height) == (300, 200)
    assert len(frames) == 60, "the clip has the 60 frames asked for"
    assert plays == 0 and all(abs(d - 1 / 60) < 1e-9 for d in delays)
    assert abs(sum(delays) - 1.0) < 1e-6, "60 frames at the world's 60 steps/s: one second"
    # Each frame is the server's frame of its episode and step, pixel for pixel.
    compared = 0
    for (episode, step), frame in zip(steps, frames):
        if (episode, step) in served:
            assert np.array_equal(frame, served[(episode, step)]), (episode, step)
            compared += 1
    assert compared >= 55, "the test's own subscriber saw %d of the clip's frames" % compared
    first, last = steps[0], steps[-1]
    assert clip["name"] == "world-%d-e%d-s%d-to-e%d-s%d.png" % (world, *first, *last)
