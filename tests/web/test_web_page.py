"""pong-web in a real headless Chromium against the real pong-server: the page lists a world the
test created, its canvas shows the server's frame pixel for pixel, frames advance, and bad
WebSocket input is refused with a clear error while the gateway serves on."""

import json
import os
import subprocess
import time
import urllib.request

import numpy as np

import pong_client
from pong_client.frames import decode_frame
from pong.v1 import pong_pb2

from conftest import WebProcess, binary, wait_for

CYCLE = [pong_pb2.ACTION_UP, pong_pb2.ACTION_STEADY, pong_pb2.ACTION_DOWN]

# Reads a world's canvas back: its size, the episode and step it says it shows, one '1'/'0'
# per pixel (red channel above 127), and how many pixels are neither pure black nor pure white.
READ_CANVAS = """
const canvas = document.querySelector('canvas[data-world="' + arguments[0] + '"]');
if (!canvas || canvas.dataset.step === undefined) return null;
const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
const bits = new Array(data.length / 4);
let grey = 0;
for (let i = 0, j = 0; j < data.length; ++i, j += 4) {
  bits[i] = data[j] > 127 ? '1' : '0';
  const v = data[j];
  if (!((v === 0 || v === 255) && data[j + 1] === v && data[j + 2] === v && data[j + 3] === 255))
    ++grey;
}
return [canvas.width, canvas.height, Number(canvas.dataset.episode),
        Number(canvas.dataset.step), bits.join(''), grey];
"""


def stats(web):
    with urllib.request.urlopen(web.url + "api/stats", timeout=10) as response:
        return json.load(response)


def shown(browser, world):
    return browser.execute_script(READ_CANVAS, str(world))


def drive_until_drawn(client, browser, world, steps):
    """Steps `world` (lock-step) until the page has drawn one of its frames, then `steps` more;
    returns {(episode, step): observation} of every step and the last observation."""
    seen = {}
    last = client.reset(world)
    seen[(last.episode, last.step)] = last
    deadline = time.monotonic() + 30
    remaining = None
    i = 0
    while remaining is None or remaining > 0:
        assert time.monotonic() < deadline, "the page drew no frame of world %d" % world
        last = client.step(world, CYCLE[i % len(CYCLE)])
        i += 1
        if last.terminated or last.truncated:
            last = client.reset(world)
        seen[(last.episode, last.step)] = last
        if remaining is None:
            if shown(browser, world) is not None:
                remaining = steps
        else:
            remaining -= 1
        time.sleep(0.02)
    return seen, last


def test_the_page_lists_a_world_the_test_created(web, gt_server, browser):
    with pong_client.Client(gt_server.endpoint) as client:
        world = client.create_world({}, seed=5).world_id
        browser.get(web.url)
        # The list is redrawn every second: its cells are read in one script.
        cells = wait_for(lambda: browser.execute_script(
            "const row = document.querySelector('tr[data-world=\"' + arguments[0] + '\"]');"
            "return row && Array.from(row.cells, (td) => td.textContent);", str(world)),
            "world %d in the page's list" % world)
        assert cells[1] == str(world)
        assert cells[3] == "lock-step"


def test_the_canvas_shows_the_servers_frame_pixel_for_pixel_and_frames_advance(
        web, gt_server, browser, artifacts):
    with pong_client.Client(gt_server.endpoint) as client:
        world = client.create_world({}, seed=11).world_id
        browser.get(web.url + "?world=%d" % world)
        seen, last = drive_until_drawn(client, browser, world, steps=25)
        # Lock-step: nothing moves once the test stops stepping, so the page ends on `last`.
        canvas = wait_for(lambda: (lambda c: c if c and (c[2], c[3]) == (last.episode, last.step)
                                   else None)(shown(browser, world)),
                          "the page to draw episode %d step %d" % (last.episode, last.step))
        width, height, _, _, bits, grey = canvas
        expected = decode_frame(last.frame)
        assert (width, height) == (expected.shape[1], expected.shape[0])
        drawn = np.frombuffer(bits.encode(), dtype=np.uint8).reshape(height, width) - ord("0")
        assert grey == 0, "every canvas pixel is pure black or pure white"
        assert np.array_equal(drawn, expected), (
            "%d of %d pixels differ from the server's frame"
            % (int((drawn != expected).sum()), expected.size))
        browser.save_screenshot(os.path.join(artifacts, "pong-web-world.png"))

        # Frames advance: more steps, a later frame drawn.
        for action in CYCLE * 3:
            last = client.step(world, action)
            if last.terminated or last.truncated:
                last = client.reset(world)
        wait_for(lambda: (lambda c: c and (c[2], c[3]) == (last.episode, last.step))(
                     shown(browser, world)),
                 "the page to advance to episode %d step %d" % (last.episode, last.step))
        viewer = stats(web)["viewers"][0]
        assert viewer["watching"] == [{"source": 0, "world": str(world)}]


# Opens a WebSocket to the gateway, sends arguments[0] (a string, or an array of byte values
# for a binary message) and reports what came back and how it closed.
PROBE = """
const [payload, done] = [arguments[0], arguments[arguments.length - 1]];
const socket = new WebSocket('ws://' + location.host + '/ws');
const texts = [];
socket.onopen = () => socket.send(typeof payload === 'string' ? payload
                                                               : new Uint8Array(payload));
socket.onmessage = (event) => { if (typeof event.data === 'string') texts.push(event.data); };
socket.onclose = (event) => done({code: event.code, texts});
"""


def test_bad_websocket_input_gets_a_clear_error_and_a_closed_socket_and_the_gateway_serves_on(
        web, gt_server, browser):
    browser.get(web.url)
    cases = {
        "not json {": "not JSON",
        "[1, 2]": "not a JSON object",
        '{"cmd": "fly", "world": "1"}': 'unknown command "fly"',
        '{"cmd": "watch", "world": "12x"}': "decimal world id",
        '{"cmd": "watch", "world": "1", "source": 3}': '"source" must be an integer in [0, 1)',
        '{"cmd": "ack", "frames": 5}': "an ack of 5 frames, but 0 were sent",
        '{"cmd": "ack", "frames": -2}': '"frames" of an ack must be an integer >= 0',
        "x" * 5000: "more than the 4096",
        "y" * 500000: "more than the 4096",
    }
    for payload, error in cases.items():
        result = browser.execute_async_script(PROBE, payload)
        assert result["code"] == 1008, (payload[:40], result)
        messages = [json.loads(t) for t in result["texts"]]
        errors = [m["message"] for m in messages if m["type"] == "error"]
        assert len(errors) == 1 and error in errors[0], (payload[:40], messages)
    binary = browser.execute_async_script(PROBE, [1, 2, 3])
    assert binary["code"] == 1008 and "binary message" in binary["texts"][-1]
    huge = browser.execute_async_script(PROBE, "z" * (2 << 20))
    assert huge["code"] != 1000, "a message over 1 MiB is cut off unread (too big)"

    # The gateway serves on: a good command still works, the page still loads.
    with pong_client.Client(gt_server.endpoint) as client:
        world = client.create_world({}, seed=2).world_id
        browser.get(web.url + "?world=%d" % world)
        drive_until_drawn(client, browser, world, steps=2)
    assert stats(web)["bad_commands"] == len(cases) + 1


def test_a_non_loopback_listen_address_needs_insecure(gt_server):
    refused = subprocess.run([binary("PONG_WEB"), "--server", gt_server.endpoint, "--stream",
                              gt_server.stream_endpoint, "--listen", "0.0.0.0:0"],
                             capture_output=True, text=True, timeout=30)
    assert refused.returncode == 1
    assert "not a loopback address" in refused.stderr and "--insecure" in refused.stderr
    gateway = WebProcess(gt_server, ["--insecure"], listen="0.0.0.0:0")
    assert "WARNING" in gateway.startup
    try:
        with urllib.request.urlopen(gateway.url.replace("0.0.0.0", "127.0.0.1"), timeout=10) as r:
            assert r.status == 200
    finally:
        gateway.close()
