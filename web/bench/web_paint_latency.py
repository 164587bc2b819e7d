#!/usr/bin/env python3
"""pong-web's frame latency from the server's publish to the browser's paint, in real headless
Chromium (docs/WEB.md, "Latency benchmark"; figures in docs/PERFORMANCE.md).

Starts the real pong-server and, per run, a fresh pong-web; creates one real-time world at
--rate frames per second in the run's frame encoding; opens N pages of the gateway watching it
(`/?world=ID`), as windows spread over --browsers headless Chromium processes (Debian's
chromium and chromedriver through Selenium; windows, not tabs: a headless Chromium paints only
the tab in front of each window, so a background tab draws nothing). For every frame it
pairs

  publish: the receipt of the frame by a plain ZeroMQ subscriber of the server's stream, the
           same hop the gateway's own subscription takes, and
  paint:   the page's stamp once it has drawn the frame in its requestAnimationFrame callback
           (web/page/app.js, `window.pongWeb.paints`: performance.timeOrigin + now()),

both on the machine's one clock, and reports per run one Markdown row: the pages that painted
in the measured seconds of those opened, the latency's p50 and p99 over every (page, frame
painted), the frames painted per page per second, the gateway's CPU (user + system,
/proc/PID/stat) per page in percent of one core, the WebSocket payload per page per frame (and
per second at the world's rate), and the frames the gateway dropped.

Every wait on a browser is bounded, so that a run on a loaded machine ends in bounded time: a
page is opened without waiting for its load (page load strategy "none"), within --page-timeout
and for --open-budget seconds in all (the pages not opened by then are reported so), their
start-up is waited for up to --startup-timeout (their WebSockets seen at the gateway's
/api/stats), the gateway is stopped before the pages are read (they then draw nothing more),
and each page is read within --page-timeout or counted as not read. A page that did not paint
is reported, not waited for.

    PYTHONPATH=build/python /usr/bin/python3 web/bench/web_paint_latency.py \\
        --pong-server build/server/pong-server --pong-web build/web/pong-web \\
        [--viewers 1,16,64] [--browsers 4] [--encodings packed,bytes,row-runs]
"""

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
import urllib.request

import numpy as np

from pong_client.server_process import ServerProcess
from web_bench_setup import PublishTimes, cpu_seconds, create_world, start_gateway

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
    # Navigation returns at once; the pages' start-up is waited for at the gateway.
    options.page_load_strategy = "none"
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def open_pages(drivers, url, viewers, budget_s):
    """Up to `viewers` windows over `drivers`, each navigating to `url` (not waited for), for
    at most `budget_s` seconds; returns [(driver, window handle)] of those opened."""
    from selenium.common.exceptions import WebDriverException

    pages, deadline = [], time.time() + budget_s
    for i in range(viewers):
        if time.time() > deadline:
            break
        driver = drivers[i % len(drivers)]
        try:
            if any(d is driver for d, _ in pages):
                driver.switch_to.new_window("window")
            driver.get(url)
            pages.append((driver, driver.current_window_handle))
        except (WebDriverException, OSError):
            pass  # not opened within --page-timeout: counted as not opened
    return pages


def wait_for_viewers(url, viewers, timeout_s):
    """Waits up to `timeout_s` for `viewers` WebSockets that have been sent frames; returns
    how many there are."""
    deadline = time.time() + timeout_s
    while True:
        with urllib.request.urlopen(url + "api/stats", timeout=10) as answer:
            started = sum(1 for v in json.load(answer)["viewers"] if v["sent"] > 5)
        if started >= viewers or time.time() > deadline:
            return started
        time.sleep(0.5)


def collect(pages, start_ms):
    """Each page's measurements (None for one not read within the page timeout)."""
    from selenium.common.exceptions import WebDriverException

    collected = []
    for driver, handle in pages:
        try:
            driver.switch_to.window(handle)
            collected.append(driver.execute_script(COLLECT, start_ms))
        except (WebDriverException, OSError):
            collected.append(None)
    return collected


def close_pages(drivers, pages):
    from selenium.common.exceptions import WebDriverException

    for driver, handle in pages:
        try:
            if handle != driver.window_handles[0]:  # each browser keeps its first window
                driver.switch_to.window(handle)
                driver.close()
        except (WebDriverException, OSError):
            pass
    for driver in drivers:
        driver.switch_to.window(driver.window_handles[0])
        driver.get("about:blank")


def run(args, server, drivers, encoding, viewers):
    web, url = start_gateway(args.pong_web, server, "--viewer-queue", str(args.viewer_queue),
                             "--ack-window", str(args.ack_window))
    client, world = create_world(server, encoding, args.rate)
    publish = PublishTimes(server, world)
    published = publish.times
    pages = []
    timings = {}
    try:
        begun = time.time()
        pages = open_pages(drivers, url + "?world=%d" % world, viewers, args.open_budget)
        timings["open_s"] = time.time() - begun
        begun = time.time()
        started = wait_for_viewers(url, len(pages), args.startup_timeout)
        timings["startup_s"] = time.time() - begun
        time.sleep(args.warmup)
        start_ms = time.time() * 1000
        cpu_start, wall_start = cpu_seconds(web.pid), time.time()
        time.sleep(args.seconds)
        cpu, wall = cpu_seconds(web.pid) - cpu_start, time.time() - wall_start
        end_ms = time.time() * 1000
        with urllib.request.urlopen(url + "api/stats", timeout=10) as answer:
            stats = json.load(answer)
        web.terminate()  # the pages draw nothing more while they are read
        web.wait()
        begun = time.time()
        collected = collect(pages, start_ms)
        timings["collect_s"] = time.time() - begun
        client.close_world(world)
    finally:
        publish.stop()
        if web.poll() is None:
            web.terminate()
            web.wait()
        client.close()
        close_pages(drivers, pages)

    latencies, painted, total_bytes, total_frames, pages_painted = [], 0, 0, 0, 0
    for page in collected:
        if page is None:
            continue
        pages_painted += any(start_ms <= paint_ms <= end_ms for _, _, paint_ms in page["paints"])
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
    painted_per_s = painted / max(len(pages), 1) / ((end_ms - start_ms) / 1000)
    return {"encoding": encoding, "viewers": viewers, "browsers": min(len(drivers), viewers),
            "opened": len(pages), "started": started, "painted_pages": pages_painted,
            "read": sum(1 for page in collected if page is not None), **timings,
            "paired": len(latencies),
            "p50_ms": float(np.percentile(latencies, 50)) if len(latencies) else float("nan"),
            "p99_ms": float(np.percentile(latencies, 99)) if len(latencies) else float("nan"),
            "painted_per_s": painted_per_s,
            "cpu_percent_per_viewer": 100 * cpu / wall / max(len(pages), 1),
            "bytes_per_frame": bytes_per_frame,
            "kb_per_s": bytes_per_frame * args.rate / 1000,
            "dropped": stats.get("frames_dropped")}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pong-server", required=True)
    parser.add_argument("--pong-web", required=True)
    parser.add_argument("--viewers", default="1,16,64")
    parser.add_argument("--browsers", type=int, default=4,
                        help="Chromium processes the pages are spread over (as windows)")
    parser.add_argument("--encodings", default="packed,bytes,row-runs")
    parser.add_argument("--rate", type=float, default=60, help="the world's frames per second")
    parser.add_argument("--seconds", type=float, default=10, help="measured, per run")
    parser.add_argument("--warmup", type=float, default=3)
    parser.add_argument("--viewer-queue", type=int, default=8)
    parser.add_argument("--ack-window", type=int, default=2,
                        help="pong-web --ack-window (0: the pages' acks change nothing)")
    parser.add_argument("--open-budget", type=float, default=300,
                        help="seconds to open the pages in, at most (the rest are not opened)")
    parser.add_argument("--startup-timeout", type=float, default=60,
                        help="seconds to wait for the pages' WebSockets, at most")
    parser.add_argument("--page-timeout", type=float, default=30,
                        help="seconds one WebDriver command (opening or reading a page) may "
                             "take, at most")
    args = parser.parse_args()
    from selenium.webdriver.remote.remote_connection import RemoteConnection

    RemoteConnection.set_timeout(args.page_timeout)
    counts = [int(v) for v in args.viewers.split(",")]
    profiles = tempfile.mkdtemp(prefix="pong-web-bench-")
    drivers = [browser(os.path.join(profiles, str(i)))
               for i in range(min(args.browsers, max(counts)))]
    print("| encoding | pages (Chromiums) | painted | p50 ms | p99 ms | painted/s per page | "
          "gateway CPU % per page | bytes per page per frame | kB/s per page | dropped |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    try:
        with ServerProcess(args.pong_server) as server:
            for encoding in args.encodings.split(","):
                for viewers in counts:
                    r = run(args, server, drivers, encoding, viewers)
                    print("| %s | %d (%d) | %d | %.1f | %.1f | %.1f | %.2f | %.0f | %.1f | %s |"
                          % (r["encoding"], r["viewers"], r["browsers"], r["painted_pages"],
                             r["p50_ms"], r["p99_ms"], r["painted_per_s"],
                             r["cpu_percent_per_viewer"], r["bytes_per_frame"], r["kb_per_s"],
                             r["dropped"]), flush=True)
                    print("  %d pages opened in %.0f s, %d started within %.0f s, %d read in "
                          "%.0f s; load %s" % (r["opened"], r["open_s"], r["started"],
                                               r["startup_s"], r["read"], r["collect_s"],
                                               " ".join(open("/proc/loadavg").read().split()[:3])),
                          file=sys.stderr, flush=True)
    finally:
        for driver in drivers:
            driver.quit()
        shutil.rmtree(profiles, ignore_errors=True)


if __name__ == "__main__":
    main()
