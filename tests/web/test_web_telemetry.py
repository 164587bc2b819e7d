"""The agent's view in the browser: bootstrap-agent --telemetry, pong-web --telemetry and
headless Chromium, against the real pong-server. The overlay's boxes are drawn for the frame
they belong to, and each matches the object it tracks within 1 px: the paddles' boxes stand at
the paddles' true x (GetGroundTruth of a world of the same configuration), and every box is the
bounding box of its object's pixels in the server's frame the page shows."""

import json
import os
import socket
import subprocess
import threading
import urllib.request

import numpy as np
import pytest

import pong_client

from conftest import WebProcess, binary, wait_for

TOLERANCE_PX = 1

# The tile's frame and the telemetry drawn over it, when both are of the same step (then the
# tile is paused there); and the overlay's alpha at the middle of each tracked object's left
# edge, where its box is stroked two pixels out (its right edge when the left one would be
# outside the frame: the puck at the left border).
READ_OVERLAY = """
const tile = window.pongWeb.tiles.get(arguments[0]);
if (!tile || !tile.overlayShown) return null;
const frame = tile.history[tile.shown];
const perceived = tile.overlayShown;
if (frame.episode !== perceived.episode || frame.step !== perceived.step) return null;
setPaused(tile, true);  // the page's pause: the screenshot shows this frame and its overlay
const alpha = perceived.objects.filter((o) => o.tracked).map((o) => {
  const x = o.box[0] >= 2 ? o.box[0] - 2 : o.box[2] + 2;
  const y = Math.round((o.box[1] + o.box[3]) / 2);
  return tile.overlayContext.getImageData(x, y, 1, 1).data[3];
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
    assert all(a > 0 for a in shown["alpha"]), ("every tracked box is drawn on the overlay",
                                                 shown["alpha"], perceived["objects"])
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


# What the tile shows of the agent's learning: the "learned" message, the background canvas's
# pixels, the frame shown and the telemetry drawn over it.
READ_LEARNED = """
const tile = window.pongWeb.tiles.get(arguments[0]);
if (!tile || !tile.learned || !tile.overlayShown) return null;
const learned = tile.learned.learned;
if (learned.refinement === null) return null;
setPaused(tile, true);
const canvas = tile.node.querySelector('canvas.background');
const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
let bits = '';
for (let i = 0; i < data.length; i += 4) bits += data[i] > 127 ? '1' : '0';
const frame = tile.history[tile.shown];
tile.node.querySelector('details.learned').open = true;
return {message: tile.learned, background: bits, perceived: tile.overlayShown,
        frame: Array.from(frame.pixels).join(''), width: frame.width, height: frame.height,
        table: Array.from(tile.node.querySelectorAll('.learned .objects tbody tr'))
                   .map((r) => Array.from(r.cells).map((c) => c.textContent)),
        refinement: tile.node.querySelector('.learned .refinement').textContent};
"""


def bits_array(text, height, width):
    return (np.frombuffer(text.encode(), dtype=np.uint8) - ord("0")).reshape(height, width)


def test_an_experiment_trial_shows_what_it_learned_and_telemetry_changes_no_result(
        gt_server, browser, artifacts, tmp_path):
    import zmq

    from pong.telemetry.v1 import telemetry_pb2

    telemetry = "tcp://127.0.0.1:%d" % free_port()
    # Trial 0 of fig5's four arms (random, full, loi, loo), interleaved on one connection to the
    # real server, so that loi's trial runs from the start.
    command = [binary("BOOTSTRAP_AGENT"), "experiment", "fig5", "--server", gt_server.endpoint,
               "--trials", "1", "--episodes", "30", "--jobs", "1", "--batch", "4", "--no-plots",
               "--no-progress", "--out", str(tmp_path / "watched"), "--telemetry", telemetry]
    context = zmq.Context()
    subscriber = context.socket(zmq.SUB)
    subscriber.setsockopt(zmq.RCVTIMEO, 60000)
    subscriber.setsockopt_string(zmq.SUBSCRIBE, "trial/0/agent/2/")  # loi's trial alone
    subscriber.connect(telemetry)
    experiment = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                  text=True)
    web = WebProcess(gt_server, ["--telemetry", telemetry])
    try:
        topic, body = subscriber.recv_multipart()
        first = telemetry_pb2.Telemetry.FromString(body)
        assert topic == b"trial/0/agent/2/" and first.trial == "trial/0/agent/2/"
        assert first.agent == "loi"
        world = first.world_id
        browser.get(web.url + "?world=%d" % world)
        for _ in range(200):  # the subscription gets loi's trial and nothing else
            topic, body = subscriber.recv_multipart()
            message = telemetry_pb2.Telemetry.FromString(body)
            assert (topic, message.world_id) == (b"trial/0/agent/2/", world)
        shown = wait_for(lambda: browser.execute_script(READ_LEARNED, "0/%d" % world),
                         "loi's refinement in the page", timeout_s=200)
        browser.save_screenshot(os.path.join(artifacts, "pong-web-learned.png"))
    finally:
        experiment.kill()
        experiment.wait()
        subscriber.close(linger=0)
        context.term()
        web.close()

    learned = shown["message"]["learned"]
    assert [o["name"] for o in learned["objects"]] == ["l", "r", "p"]
    assert [row[0] for row in shown["table"]] == ["l", "r", "p"], "Table I in the page"
    assert learned["surface_variables"] == ["y_l", "y_r", "x_p", "y_p"]
    assert len(learned["derived_variables"]) == 10
    refinement = learned["refinement"]
    assert refinement["method"] == "leave-one-in"
    assert set(refinement["kept"]) <= set(learned["derived_variables"]) and refinement["kept"]
    assert "kept: " + ", ".join(refinement["kept"]) in shown["refinement"]

    # The background drawn is the one learned, and it is the static part of the frame shown:
    # every wall row of the frame, and nothing the frame does not show (the default world has
    # no pixel noise).
    height, width = shown["height"], shown["width"]
    background = bits_array(shown["background"], learned["height"], learned["width"])
    frame = bits_array(shown["frame"], height, width)
    assert background.shape == frame.shape
    assert not (background & (1 - frame)).any(), "the background is part of every frame"
    walls = frame.all(axis=1)
    assert walls.any() and background[walls].all()

    # The qualitative state: each derived value's [-]/[0]/[+] around the landmark 0 (tolerance
    # 0.25 px), none where the value is undefined, and a difference is its operands' difference.
    perceived = shown["perceived"]
    surface = dict((name, value) for name, value in perceived["surface"])
    in_use = []
    for name, value, qual, used in perceived["derived"]:
        if value is None:
            assert qual is None, name
            continue
        assert qual == ("[-]" if value < -0.25 else "[+]" if value > 0.25 else "[0]"), name
        if " - " in name:
            a, b = name.split(" - ")
            if surface[a] is not None and surface[b] is not None:
                assert value == pytest.approx(surface[a] - surface[b]), name
        if used:
            in_use.append(name)
    assert in_use, "some derived variables are in use"

    # Telemetry with a subscriber to every trial changes nothing: a small embedded run with
    # it is byte-identical to one without it.
    small = [binary("BOOTSTRAP_AGENT"), "experiment", "fig5", "--trials", "4", "--episodes",
             "10", "--no-plots", "--no-progress"]
    endpoint = "tcp://127.0.0.1:%d" % free_port()
    context = zmq.Context()
    everything = context.socket(zmq.SUB)
    everything.setsockopt_string(zmq.SUBSCRIBE, "")
    everything.connect(endpoint)
    received = []
    reading = threading.Thread(target=lambda: drain(everything, received))
    reading.start()
    try:
        subprocess.run(small + ["--out", str(tmp_path / "on"), "--telemetry", endpoint],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    finally:
        reading.join()
        everything.close(linger=0)
        context.term()
    assert received and received[0] > 0, "the subscriber got telemetry"
    subprocess.run(small + ["--out", str(tmp_path / "off")], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for name in ("trials.csv", "summary.json"):
        assert (tmp_path / "on" / name).read_bytes() == (tmp_path / "off" / name).read_bytes()


def drain(socket_, count):
    """Reads `socket_` until nothing came for 3 s after the first message (waited for up to
    120 s); appends the number of messages to count."""
    import zmq

    socket_.setsockopt(zmq.RCVTIMEO, 120000)
    n = 0
    while True:
        try:
            socket_.recv_multipart()
        except zmq.Again:
            break
        n += 1
        socket_.setsockopt(zmq.RCVTIMEO, 3000)
    count.append(n)
