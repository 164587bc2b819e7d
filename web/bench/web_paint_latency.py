#!/usr/bin/env python3
"""pong-web's frame latency from the server's publish to the browser's paint, in real headless
Chromium (docs/WEB.md, "Latency benchmark"; figures in docs/PERFORMANCE.md).

Starts the real pong-server and, per run, a fresh pong-web; creates one real-time world at
--rate frames per second in the run's frame encoding; opens N pages of the gateway watching it
(`/?world=ID`), as tabs spread over --browsers headless Chromium processes (Debian's chromium
and chromedriver through Selenium: every headless tab is visible, so each paints at the
browser's frame rate). For every frame it pairs

  publish: the receipt of the frame by a plain ZeroMQ subscriber of the server's stream, the
           same hop the gateway's own subscription takes, and
  paint:   the page's stamp once it has drawn the frame in its requestAnimationFrame callback
           (web/page/app.js, `window.pongWeb.paints`: performance.timeOrigin + now()),

both on the machine's one clock, and reports per run one Markdown row: the latency's p50 and
p99 over every (page, frame painted), the frames painted per page per second, the gateway's CPU (user + system,
/proc/PID/stat) per page in percent of one core, the WebSocket payload per page per frame (and
per second at the world's rate), and the frames the viewer queues dropped.

    PYTHONPATH=build/python /usr/bin/python3 web/bench/web_paint_latency.py \\
        --pong-server build/server/pong-server --pong-web build/web/pong-web \\
        [--viewers 1,16,64] [--browsers 4] [--encodings packed,bytes,row-runs]
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.request

import numpy as np
import zmq

import pong_client
from pong.v1 import pong_pb2
from pong_client.server_process import ServerProcess

ENCODINGS = {"packed": pong_pb2.FRAME_ENCODING_PACKED_BITS,
             "bytes": pong_pb2.FRAME_ENCODING_BYTES,
             "row-runs": pong_pb2.FRAME_ENCODING_ROW_RUNS}
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"

# Everything one page measured: its paints since `arguments[0]` (ms since the epoch) and the
# bytes and frames it received.
COLLECT = """
const since = arguments[0];
const p = window.pongWeb;
const paints = p.paints.filter((x) => x[4] >= since);
return {paints: paints.map((x) => [x[2], x[3], x[4]]), bytes: p.bytesReceived,
        frames: p.framesReceived};
"""


def browser(profile):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--disable-background-timer-throttling",
                 "--disable-renderer-backgrounding", "--disable-backgrounding-occluded-windows",
                 "--window-size=800,700", "--user-data-dir=%s" % profile):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def open_pages(drivers, url, viewers):
    """`viewers` tabs over `drivers`, each on `url`; returns [(driver, window handle)]."""
    pages = []
    for i in range(viewers):
        driver = drivers[i % len(drivers)]
        if any(d is driver for d, _ in pages):
            driver.switch_to.new_window("tab")
        driver.get(url)
        pages.append((driver, driver.current_window_handle))
    return pages


def run(args, server, drivers, encoding, viewers):
    web = subprocess.Popen([args.pong_web, "--server", server.endpoint, "--stream",
                            server.stream_endpoint, "--listen", "127.0.0.1:0",
                            "--viewer-queue", str(args.viewer_queue)],
                           stderr=subprocess.PIPE, text=True)
    line = web.stderr.readline()
    url = re.search(r"serving (http://\S+/)", line).group(1)
    client = pong_client.Client(server.endpoint)
    world = client.create_world({}, seed=1, encoding=ENCODINGS[encoding],
                                tick_rate_hz=args.rate).world_id
    published = {}
    stop = threading.Event()

    def subscribe():
        sub = zmq.Context.instance().socket(zmq.SUB)
        sub.setsockopt(zmq.RCVTIMEO, 100)
        sub.setsockopt_string(zmq.SUBSCRIBE, "world/%d/" % world)
        sub.connect(server.stream_endpoint)
        frame = pong_pb2.StreamFrame()
        while not stop.is_set():
            try:
                parts = sub.recv_multipart()
            except zmq.Again:
                continue
            now = time.time()
            frame.ParseFromString(parts[-1])
            published[(frame.observation.episode, frame.observation.step)] = now
        sub.close(linger=0)

    subscriber = threading.Thread(target=subscribe, daemon=True)
    subscriber.start()
    try:
        pages = open_pages(drivers, url + "?world=%d" % world, viewers)
        time.sleep(args.warmup)
        start_ms = time.time() * 1000
        cpu_start, wall_start = cpu_seconds(web.pid), time.time()
        time.sleep(args.seconds)
        cpu, wall = cpu_seconds(web.pid) - cpu_start, time.time() - wall_start
        end_ms = time.time() * 1000
        collected = []
        for driver, handle in pages:
            driver.switch_to.window(handle)
            collected.append(driver.execute_script(COLLECT, start_ms))
        with urllib.request.urlopen(url + "api/stats", timeout=10) as answer:
            stats = json.load(answer)
        for driver, handle in pages[len(drivers):]:  # each browser keeps its first tab
            driver.switch_to.window(handle)
            driver.close()
        for driver in drivers:
            driver.switch_to.window(driver.window_handles[0])
            driver.get("about:blank")
        client.close_world(world)
    finally:
        stop.set()
        subscriber.join()
        web.terminate()
        web.wait()
        client.close()

    latencies, painted, total_bytes, total_frames = [], 0, 0, 0
    for page in collected:
        total_bytes += page["bytes"]
        total_frames += page["frames"]
        for episode, step, paint_ms in page["paints"]:
            if paint_ms > end_ms:
                continue
            painted += 1
            sent = published.get((episode, step))
            if sent is not None:
                latencies.append(paint_ms - sent * 1000)
    latencies = np.array(latencies)
    bytes_per_frame = total_bytes / max(total_frames, 1)
    painted_per_s = painted / viewers / ((end_ms - start_ms) / 1000)
    return {"encoding": encoding, "viewers": viewers, "browsers": min(len(drivers), viewers),
            "paired": len(latencies),
            "p50_ms": float(np.percentile(latencies, 50)) if len(latencies) else float("nan"),
            "p99_ms": float(np.percentile(latencies, 99)) if len(latencies) else float("nan"),
            "painted_per_s": painted_per_s,
            "cpu_percent_per_viewer": 100 * cpu / wall / viewers,
            "bytes_per_frame": bytes_per_frame,
            "kb_per_s": bytes_per_frame * args.rate / 1000,
            "dropped": stats.get("frames_dropped")}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pong-server", required=True)
    parser.add_argument("--pong-web", required=True)
    parser.add_argument("--viewers", default="1,16,64")
    parser.add_argument("--browsers", type=int, default=4,
                        help="Chromium processes the pages are spread over (as tabs)")
    parser.add_argument("--encodings", default="packed,bytes,row-runs")
    parser.add_argument("--rate", type=float, default=60, help="the world's frames per second")
    parser.add_argument("--seconds", type=float, default=10, help="measured, per run")
    parser.add_argument("--warmup", type=float, default=3)
    parser.add_argument("--viewer-queue", type=int, default=8)
    args = parser.parse_args()
    counts = [int(v) for v in args.viewers.split(",")]
    profiles = tempfile.mkdtemp(prefix="pong-web-bench-")
    drivers = [browser(os.path.join(profiles, str(i)))
               for i in range(min(args.browsers, max(counts)))]
    print("| encoding | pages (Chromiums) | p50 ms | p99 ms | painted/s per page | "
          "gateway CPU % per page | bytes per page per frame | kB/s per page | dropped |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    try:
        with ServerProcess(args.pong_server) as server:
            for encoding in args.encodings.split(","):
                for viewers in counts:
                    r = run(args, server, drivers, encoding, viewers)
                    print("| %s | %d (%d) | %.1f | %.1f | %.1f | %.2f | %.0f | %.1f | %s |" % (
                        r["encoding"], r["viewers"], r["browsers"], r["p50_ms"], r["p99_ms"],
                        r["painted_per_s"], r["cpu_percent_per_viewer"], r["bytes_per_frame"],
                        r["kb_per_s"], r["dropped"]), flush=True)
    finally:
        for driver in drivers:
            driver.quit()
        shutil.rmtree(profiles, ignore_errors=True)


if __name__ == "__main__":
    main()
