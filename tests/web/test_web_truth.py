"""Ground truth beside the frames, in a real headless Chromium: pong-web asks the server for the
ground truth of the worlds it shows, as an ordinary client, and the page draws the true boxes
over the frame; where the server does not serve it (no --ground-truth, or another client's
world), the page says so plainly and draws nothing.

The server gives a world's ground truth to its owner only: on a CURVE server the owner is a key,
so the test and the gateway that share the key "tools" both read the truth of the test's world.
"""

import os
import subprocess

import numpy as np
import pytest

import pong_client
from pong_client.server_process import ServerProcess

from conftest import WebProcess, binary, wait_for
from test_web_page import drive_until_drawn

# What the page drew of the server's ground truth for the frame shown: the frame's episode and
# step, the boxes it outlined (rendered pixels: x, y, width, height), the truth canvas' alpha
# (1 where anything is drawn) and the truth panel's text and whether it says "available".
READ_TRUTH = """
const canvas = document.querySelector('canvas[data-world="' + arguments[0] + '"]');
if (!canvas) return null;
const tile = window.pongWeb.tiles.get('0/' + arguments[0]);
const node = canvas.closest('.tile');
const panel = node.querySelector('.truth-panel');
const truth = node.querySelector('canvas.truth');
let alpha = null;
if (truth.width > 0) {
  const data = truth.getContext('2d').getImageData(0, 0, truth.width, truth.height).data;
  alpha = new Array(data.length / 4);
  for (let i = 0; i < alpha.length; ++i) alpha[i] = data[4 * i + 3] > 0 ? '1' : '0';
  alpha = alpha.join('');
}
return {episode: Number(canvas.dataset.episode), step: Number(canvas.dataset.step),
        shown: tile.truthShown, width: truth.width, height: truth.height, alpha,
        panel: panel.hidden ? null : panel.textContent, available: panel.dataset.available};
"""

# Every pixel of the dashed outline one pixel outside a box (x, y, w, h).
def outline(box):
    x, y, w, h = box
    ring = set()
    for i in range(x - 1, x + w + 1):
        ring.add((i, y - 1))
        ring.add((i, y + h))
    for j in range(y - 1, y + h + 1):
        ring.add((x - 1, j))
        ring.add((x + w, j))
    return ring


@pytest.fixture
def keys(tmp_path):
    """pong-keygen pairs "server" and "tools"; tools is the only authorized client key."""
    for name in ("server", "tools"):
        result = subprocess.run([binary("PONG_KEYGEN"), str(tmp_path / name)],
                                capture_output=True, text=True, timeout=30)
        assert result.returncode == 0, result.stderr
    (tmp_path / "authorized").write_text((tmp_path / "tools.pub").read_text())
    return tmp_path


def test_the_truth_boxes_drawn_are_the_servers_ground_truth(keys, browser, artifacts):
    curve = ["--curve-secret-key", str(keys / "server.key"),
             "--authorized-keys", str(keys / "authorized")]
    with ServerProcess(binary("PONG_SERVER"), ["--ground-truth", *curve]) as server:
        key_flags = ["--server-public-key", str(keys / "server.pub"),
                     "--client-secret-key", str(keys / "tools.key")]
        web = WebProcess(server, key_flags)
        try:
            with pong_client.Client(server.endpoint, server_public_key=keys / "server.pub",
                                    client_secret_key=keys / "tools.key") as client:
                world = client.create_world({}, seed=21).world_id
                browser.get(web.url + "?world=%d" % world)
                _, last = drive_until_drawn(client, browser, world, steps=30)
                # Lock-step: the world stays at `last` once the test stops stepping, so the
                # truth the test asks for now is the truth of the frame the page ends on.
                truth = client.get_ground_truth(world)
                assert (truth.episode, truth.step) == (last.episode, last.step)
                drawn = wait_for(lambda: (lambda d: d if d and d["shown"] and (
                    d["shown"]["episode"], d["shown"]["step"]) == (last.episode, last.step)
                    else None)(browser.execute_script(READ_TRUTH, str(world))),
                    "the page to draw the ground truth of episode %d step %d"
                    % (last.episode, last.step))
                browser.save_screenshot(os.path.join(artifacts, "pong-web-truth.png"))
        finally:
            web.close()
    assert (drawn["episode"], drawn["step"]) == (last.episode, last.step)
    assert drawn["available"] == "true"
    # The boxes are the server's objects as the world renders them: the same names in the same
    # order, each within 0.5 px of its true rectangle (a puck's corner rounded to the pixel).
    boxes = drawn["shown"]["boxes"]
    assert [b["name"] for b in boxes] == [o.name for o in truth.objects]
    assert {"left_paddle", "right_paddle", "puck"} <= {b["name"] for b in boxes}
    for b, o in zip(boxes, truth.objects):
        assert abs(b["x"] - o.x) <= 0.5 and abs(b["y"] - o.y) <= 0.5, (b, o)
        assert (b["width"], b["height"]) == (o.width, o.height), (b, o)
    # And that is what the canvas shows: every drawn pixel lies on a box's dashed outline, one
    # pixel outside the box, and each outline is at least a third drawn.
    width, height = drawn["width"], drawn["height"]
    alpha = np.frombuffer(drawn["alpha"].encode(), dtype=np.uint8).reshape(height, width) - 48
    rings = [outline((b["x"], b["y"], b["width"], b["height"])) for b in boxes]
    allowed = set().union(*rings)
    stray = [(x, y) for y, x in zip(*np.nonzero(alpha)) if (x, y) not in allowed]
    assert not stray, "pixels drawn off every truth box: %s" % stray[:10]
    for b, ring in zip(boxes, rings):
        inside = [(x, y) for x, y in ring if 0 <= x < width and 0 <= y < height]
        on = sum(int(alpha[y, x]) for x, y in inside)
        assert on * 3 >= len(inside), "the outline of %s is drawn (%d of %d)" % (
            b["name"], on, len(inside))
    for o in truth.objects:
        assert o.name in drawn["panel"], drawn["panel"]


def test_the_page_says_when_the_server_does_not_serve_ground_truth(browser):
    """Two plain servers: one without --ground-truth, one with it but the world is the test's
    connection's (another client than the gateway). The page says which, and draws nothing."""
    with ServerProcess(binary("PONG_SERVER"), []) as plain, \
            ServerProcess(binary("PONG_SERVER"), ["--ground-truth"]) as owned:
        web = WebProcess(plain, ["--server", owned.endpoint, "--stream", owned.stream_endpoint])
        try:
            with pong_client.Client(plain.endpoint) as a, pong_client.Client(owned.endpoint) as b:
                world_a = a.create_world({}, seed=3).world_id
                world_b = b.create_world({}, seed=4).world_id
                browser.get(web.url + "?world=%d" % world_a)
                drive_until_drawn(a, browser, world_a, steps=3)
                said = wait_for(lambda: (lambda d: d if d and d["panel"] else None)(
                    browser.execute_script(READ_TRUTH, str(world_a))),
                    "the page to say that the server serves no ground truth")
                assert said["available"] == "false"
                assert "does not serve it" in said["panel"] and "--ground-truth" in said["panel"]
                assert said["shown"] is None and "1" not in said["alpha"]

                browser.get(web.url + "?world=%d&source=1" % world_b)
                READ_B = READ_TRUTH.replace("'0/'", "'1/'")
                wait_for(lambda: browser.execute_script(
                    "return document.querySelector('canvas[data-world=\"%d\"]') !== null"
                    % world_b), "the tile of world %d" % world_b)
                b.reset(world_b)
                said = None
                for _ in range(200):  # lock-step: frames come as the test steps
                    b.step(world_b, pong_client.WIRE_ACTIONS[pong_client.STEADY])
                    said = browser.execute_script(READ_B, str(world_b))
                    if said and said["panel"]:
                        break
                assert said and said["panel"], "the page said nothing of world %d's truth" % world_b
                assert said["available"] == "false"
                assert "another client's" in said["panel"] and "owner only" in said["panel"]
                assert said["shown"] is None
        finally:
            web.close()
