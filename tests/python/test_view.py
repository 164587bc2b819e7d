"""pong-view against the real server: --record writes readable files with the expected frames,
and --ascii draws the paddles and puck where the ground truth puts them."""

import json
import math
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np

import pong_client
from pong.v1 import pong_pb2

from conftest import binary
from media import avi_frame_count, read_png

CYCLE = [pong_pb2.ACTION_UP, pong_pb2.ACTION_UP, pong_pb2.ACTION_STEADY,
         pong_pb2.ACTION_DOWN, pong_pb2.ACTION_DOWN, pong_pb2.ACTION_DOWN]


def start_view(server, args, stdout):
    """Starts pong-view and returns once it is watching (its subscription takes a moment more
    to reach the server), so that frames the test streams next are not lost to a slow start
    on a loaded machine. The lines it printed until then are in `view.startup`."""
    view = subprocess.Popen([binary("PONG_VIEW"), "--server", server.endpoint, "--stream",
                             server.stream_endpoint, "--idle-timeout-ms", "15000", *args],
                            stdout=stdout, stderr=subprocess.PIPE, text=True)
    view.startup = ""
    while "(topic world/" not in view.startup:
        line = view.stderr.readline()
        if not line:
            break  # pong-view exited; the caller's checks report it
        view.startup += line
    time.sleep(0.3)
    return view


def drive(client, world, view, truth=False, timeout_s=30):
    """Steps `world` (resetting at episode ends) until pong-view exits; returns
    {(episode, step): (observation, action, ground truth or None)} of everything streamed."""
    seen = {}

    def note(observation, action):
        gt = client.get_ground_truth(world) if truth else None
        seen[(observation.episode, observation.step)] = (observation, action, gt)

    note(client.reset(world), pong_pb2.ACTION_UNSPECIFIED)
    deadline = time.monotonic() + timeout_s
    i = 0
    while view.poll() is None:
        assert time.monotonic() < deadline, "pong-view did not finish"
        action = CYCLE[i % len(CYCLE)]
        i += 1
        observation = client.step(world, action)
        note(observation, action)
        if observation.terminated or observation.truncated:
            note(client.reset(world), pong_pb2.ACTION_UNSPECIFIED)
        time.sleep(0.005)
    return seen


def recorded_range(stderr):
    match = re.search(r"recorded (\d+) frames \(episode (\d+), steps (\d+)\.\.(\d+)\)", stderr)
    assert match, stderr
    return tuple(int(g) for g in match.groups())


def test_record_png_frames_until_the_episode_ends(server, tmp_path):
    folder = tmp_path / "frames"
    with pong_client.Client(server.endpoint) as client:
        world = client.create_world({"max_steps": 40}, seed=3).world_id
        # No --world: pong-view picks the only open world from ListWorlds.
        view = start_view(server, ["--record", str(folder)], subprocess.DEVNULL)
        seen = drive(client, world, view)
    assert view.wait() == 0, view.stderr.read()
    count, episode, first, last = recorded_range(view.stderr.read())
    assert last == 40, "recording stops at the episode's end (the 40-step cap)"
    assert count == last - first + 1 >= 2
    files = sorted(os.listdir(folder))
    assert files == ["frame_%06d.png" % i for i in range(count)]
    for i, name in enumerate(files):
        image = read_png(folder / name)
        observation = seen[(episode, first + i)][0]
        assert image.shape == (200, 300) and set(np.unique(image)) <= {0, 255}
        assert np.array_equal(image // 255, pong_client.decode_frame(observation.frame)), name


def test_record_avi_video_with_n_frames(server, tmp_path):
    video = tmp_path / "run.avi"
    with pong_client.Client(server.endpoint) as client:
        world = client.create_world(seed=4).world_id
        client.create_world(seed=5)  # a second world: --world picks ours
        view = start_view(server, ["--world", str(world), "--record", str(video), "--frames",
                                   "12"], subprocess.DEVNULL)
        drive(client, world, view)
    assert view.wait() == 0, view.stderr.read()
    assert recorded_range(view.stderr.read())[0] == 12
    assert avi_frame_count(video) == (12, 12)


def expected_ascii(gt, cell_w, cell_h):
    """The text pong-view should draw for the world state `gt`: walls, paddles and puck."""
    frame = np.zeros((200, 300), dtype=bool)
    frame[0:2] = frame[198:200] = True
    for x in (gt.left_paddle_x, gt.right_paddle_x):
        frame[gt.paddle_y:gt.paddle_y + 30, x:x + 4] = True
    px, py = math.floor(gt.puck_x + 0.5), math.floor(gt.puck_y + 0.5)
    frame[max(py, 0):py + 4, max(px, 0):px + 4] = True
    rows = -(-200 // cell_h)
    cols = -(-300 // cell_w)
    padded = np.zeros((rows * cell_h, cols * cell_w), dtype=bool)
    padded[:200, :300] = frame
    cells = padded.reshape(rows, cell_h, cols, cell_w).any(axis=(1, 3))
    return ["".join("#" if c else "." for c in row) for row in cells]


def parse_ascii(text, rows):
    """[(header fields dict, lines)] of every frame pong-view printed."""
    lines = text.splitlines()
    frames = []
    header = re.compile(r"world (\d+) episode (\d+) step (\d+) reward (\S+) action (\S+)")
    i = 0
    while i < len(lines):
        match = header.fullmatch(lines[i])
        assert match, "line %d is not a frame header: %r" % (i, lines[i][:80])
        fields = dict(zip(("world", "episode", "step", "reward", "action"), match.groups()))
        frames.append((fields, lines[i + 1:i + 1 + rows]))
        i += 1 + rows
    return frames


def test_log_format_json_gives_one_json_object_per_line(server, tmp_path):
    with pong_client.Client(server.endpoint) as client:
        world = client.create_world(seed=6).world_id
        view = start_view(server, ["--world", str(world), "--record", str(tmp_path / "frames"),
                                   "--frames", "5", "--log-format", "json"], subprocess.DEVNULL)
        drive(client, world, view)
    assert view.wait() == 0, view.stderr.read()
    lines = (view.startup + view.stderr.read()).splitlines()
    records = [json.loads(line) for line in lines]
    assert all(set(r) == {"time", "level", "logger", "message"} for r in records), lines
    assert {r["logger"] for r in records} == {"pong-view"}
    assert records[0]["message"].startswith("watching world %d" % world)
    assert recorded_range(records[-1]["message"])[0] == 5
    # An error is a record too, and names what was wrong.
    bad = subprocess.run([binary("PONG_VIEW"), "--server", server.endpoint, "--stream",
                          server.stream_endpoint, "--ascii-cell", "4by8", "--log-format",
                          "json"], capture_output=True, text=True, timeout=30)
    assert bad.returncode == 1
    (error,) = [json.loads(line) for line in bad.stderr.splitlines()]
    assert error["level"] == "error" and "--ascii-cell wants WxH" in error["message"]


def test_ascii_shows_objects_where_the_ground_truth_puts_them(gt_server, tmp_path):
    for cell_w, cell_h in ((1, 1), (4, 8)):
        out_path = tmp_path / ("ascii_%dx%d.txt" % (cell_w, cell_h))
        with pong_client.Client(gt_server.endpoint) as client, open(out_path, "w") as out:
            world = client.create_world(seed=6).world_id
            view = start_view(gt_server, ["--world", str(world), "--ascii", "--ascii-cell",
                                          "%dx%d" % (cell_w, cell_h), "--frames", "8"], out)
            seen = drive(client, world, view, truth=True)
            client.close_world(world)
        assert view.wait() == 0, view.stderr.read()
        frames = parse_ascii(out_path.read_text(), -(-200 // cell_h))
        assert len(frames) == 8
        for fields, lines in frames:
            observation, action, gt = seen[(int(fields["episode"]), int(fields["step"]))]
            assert int(fields["world"]) == world
            assert fields["action"] == {1: "UP", 2: "DOWN", 3: "STEADY"}.get(action, "-")
            assert float(fields["reward"]) == observation.reward
            assert lines == expected_ascii(gt, cell_w, cell_h), "step %s" % fields["step"]
            if cell_w == 1:  # exact: the puck's and the paddles' corner pixels by name
                px, py = math.floor(gt.puck_x + 0.5), math.floor(gt.puck_y + 0.5)
                assert lines[py][px] == lines[py + 3][px + 3] == "#"
                assert lines[gt.paddle_y][gt.left_paddle_x] == "#"
                assert lines[gt.paddle_y + 29][gt.right_paddle_x + 3] == "#"
                assert lines[gt.paddle_y - 1][gt.left_paddle_x] == "."


def run_live_view(server, environment, tmp_path):
    """pong-view without --ascii or --record for 3 frames under `environment`."""
    out_path = tmp_path / "live.txt"
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    env.update(environment)
    with pong_client.Client(server.endpoint) as client, open(out_path, "w") as out:
        world = client.create_world(seed=7).world_id
        view = subprocess.Popen([binary("PONG_VIEW"), "--server", server.endpoint, "--stream",
                                 server.stream_endpoint, "--frames", "3", "--idle-timeout-ms",
                                 "15000"], stdout=out, stderr=subprocess.PIPE, text=True,
                                env=env)
        drive(client, world, view)
    assert view.wait() == 0, view.stderr.read()
    return out_path.read_text(), view.stderr.read()


def test_window_where_a_display_exists(server, tmp_path):
    # Qt's offscreen platform stands in for a display: the window path runs, no text is drawn.
    text, log = run_live_view(server, {"QT_QPA_PLATFORM": "offscreen"}, tmp_path)
    assert text == "" and "drawing text instead" not in log


def test_text_when_no_display_is_reachable(server, tmp_path):
    # A DISPLAY whose X server does not exist must not crash the viewer: it draws text.
    text, _ = run_live_view(server, {"DISPLAY": ":97"}, tmp_path)
    assert len(parse_ascii(text, 25)) == 3


def test_records_a_real_time_world_driven_by_the_example(server, tmp_path):
    # The example keeps its world far longer than the viewer needs on a loaded machine, and is
    # stopped with Ctrl-C (SIGINT) once the recording is done.
    example = os.path.join(os.path.dirname(__file__), "..", "..", "client", "python",
                           "examples", "realtime_world.py")
    driver = subprocess.Popen([sys.executable, example, "--endpoint", server.endpoint,
                               "--seconds", "120", "--tick-rate", "100"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert driver.stdout.readline().startswith("real-time world ")
        video = tmp_path / "realtime.avi"
        view = subprocess.run([binary("PONG_VIEW"), "--server", server.endpoint, "--stream",
                               server.stream_endpoint, "--record", str(video), "--frames", "20",
                               "--idle-timeout-ms", "5000"],
                              capture_output=True, text=True, timeout=30)
        assert view.returncode == 0, view.stderr
        count = recorded_range(view.stderr)[0]
        assert 1 <= count <= 20
        assert avi_frame_count(video) == (count, count)
    finally:
        driver.send_signal(signal.SIGINT)
        driver.wait(20)
    assert driver.returncode == 0
