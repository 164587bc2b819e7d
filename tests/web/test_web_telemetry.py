"""The agent's view in the browser: bootstrap-agent --telemetry, pong-web --telemetry and
headless Chromium, against the real pong-server. The overlay's boxes are drawn for the frame
they belong to, and each matches the object it tracks within 1 px: the paddles' boxes stand at
the paddles' true x (GetGroundTruth of a world of the same configuration), and every box is the
bounding box of its object's pixels in the server's frame the page shows."""

import json
import os
import socket
import subprocess
import urllib.request

import numpy as np

import pong_client

from conftest import WebProcess, binary, wait_for

TOLERANCE_PX = 1

# The tile's frame and the telemetry drawn over it, when both are of the same step (then the
# tile is paused there); and the overlay's alpha at the middle of each tracked object's left edge (where its box is stroked).
READ_OVERLAY = """
const tile = window.pongWeb.tiles.get(arguments[0]);
if (!tile || !tile.overlayShown) return null;
const frame = tile.history[tile.shown];
const perceived = tile.overlayShown;
if (frame.episode !== perceived.episode || frame.step !== perceived.step) return null;
setPaused(tile, true);  // the page's pause: the screenshot shows this frame and its overlay
const alpha = perceived.objects.filter((o) => o.tracked).map((o) => {
  const y = Math.round((o.box[1] + o.box[3]) / 2);
  return tile.overlayContext.getImageData(o.box[0] - 2, y, 1, 1).data[3];
});
return {perceived, alpha, width: frame.width, height: frame.height,
        bits: Array.from(frame.pixels).join('')};
"""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_overlay_boxes_match_the_objects_within_one_pixel(gt_server, browser, artifacts):
    telemetry = "tcp://127.0.0.1:%d" % free_port()
    agent = subprocess.Popen([binary("BOOTSTRAP_AGENT"), "train", "--server", gt_server.endpoint,
                              "--episodes", "100000", "--telemetry", telemetry],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    web = WebProcess(gt_server, ["--telemetry", telemetry])
    try:
        def listed():
            with urllib.request.urlopen(web.url + "api/worlds", timeout=10) as response:
                return json.load(response)["worlds"]

        world = int(wait_for(listed, "the agent's world in the gateway's list")[0]["id"])
        with pong_client.Client(gt_server.endpoint) as client:
            # The agent's world is the agent's: the true geometry comes from a world of the same
            # (default) configuration that the test owns.
            own = client.create_world({}, seed=1).world_id
            client.reset(own)
            truth = client.get_ground_truth(own)
        browser.get(web.url + "?world=%d" % world)
        shown = wait_for(lambda: browser.execute_script(READ_OVERLAY, "0/%d" % world),
                         "an overlay drawn over its own frame", timeout_s=120)
        browser.save_screenshot(os.path.join(artifacts, "pong-web-overlay.png"))
    finally:
        agent.kill()
        agent.wait()
        web.close()

    perceived = shown["perceived"]
    assert perceived["agent"] == "full"
    frame = (np.frombuffer(shown["bits"].encode(), dtype=np.uint8) - ord("0")).reshape(
        shown["height"], shown["width"])
    background = frame.all(axis=1)  # the walls: rows every pixel of which is on
    objects = {o["name"]: o for o in perceived["objects"] if o["tracked"]}
    assert {"l", "r"} <= set(objects), perceived["objects"]
    assert all(a > 0 for a in shown["alpha"]), "every tracked box is drawn on the overlay"
    assert abs(objects["l"]["box"][0] - truth.left_paddle_x) <= TOLERANCE_PX
    assert abs(objects["r"]["box"][0] - truth.right_paddle_x) <= TOLERANCE_PX
    for name, o in objects.items():
        left, top, right, bottom = o["box"]
        margin = TOLERANCE_PX + 1
        y0, x0 = max(top - margin, 0), max(left - margin, 0)
        region = frame[y0:bottom + margin + 1, x0:right + margin + 1].copy()
        region[background[y0:bottom + margin + 1]] = 0
        ys, xs = np.nonzero(region)
        assert len(ys) > 0, "object %s's box holds none of its pixels" % name
        tight = (x0 + xs.min(), y0 + ys.min(), x0 + xs.max(), y0 + ys.max())
        assert all(abs(a - b) <= TOLERANCE_PX for a, b in zip(tight, o["box"])), (name, tight,
                                                                               o["box"])
        cx, cy = o["centroid"]
        assert left <= cx <= right and top <= cy <= bottom
