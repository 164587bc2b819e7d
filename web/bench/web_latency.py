#!/usr/bin/env python3
"""pong-web's frame latency, CPU and bandwidth per viewer (docs/WEB.md, "Latency benchmark").

Starts the real pong-server and the real pong-web, creates one real-time world at --rate
frames per second in each frame encoding, and connects N headless WebSocket viewers (RFC 6455
by hand, no browser: a browser's paint cannot be timed for 64 viewers on one machine) that
watch it. For every frame it pairs

  publish: the receipt of the frame by a plain ZeroMQ subscriber of the server's stream, the
           same hop the gateway's own subscription takes (the server's publish plus one
           loopback ZeroMQ delivery), and
  receipt: each viewer's receipt of the frame's WebSocket message (its 48-byte header names
           the world, episode and step),

and reports the latency's p50 and p99 over every (viewer, frame), the gateway's CPU (user +
system, /proc/PID/stat) per viewer per second, and the bytes per viewer per frame on the
WebSocket. The viewers are spread over worker processes (--processes), each reading its
sockets with select(); their clocks are the machine's one clock (time.time()).

    PYTHONPATH=build/python /usr/bin/python3 web/bench/web_latency.py \\
        --pong-server build/server/pong-server --pong-web build/web/pong-web
"""

import argparse
import base64
import json
import multiprocessing
import os
import re
import select
import socket
import struct
import time
import urllib.request

import numpy as np

from pong_client.server_process import ServerProcess
from web_bench_setup import PublishTimes, cpu_seconds, create_world, start_gateway

HEADER = struct.Struct("<BBBBHHHxxIIxxxxQdd")  # docs/WEB.md, "The WebSocket"

def open_viewer(host, port, world):
    """A WebSocket to the gateway that watches `world` (the upgrade and command by hand)."""
    sock = socket.create_connection((host, port))
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall(("GET /ws HTTP/1.1\r\nHost: %s:%d\r\nUpgrade: websocket\r\nConnection: "
                  "Upgrade\r\nSec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n"
                  % (host, port, key)).encode())
    reply = b""
    while b"\r\n\r\n" not in reply:
        reply += sock.recv(1)
    assert reply.startswith(b"HTTP/1.1 101"), reply
    payload = json.dumps({"cmd": "watch", "world": str(world), "source": 0}).encode()
    mask = os.urandom(4)
    masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
    sock.sendall(bytes([0x81, 0x80 | len(payload)]) + mask + masked)
    sock.setblocking(False)
    return sock


class Reader:
    """The WebSocket messages of one socket, parsed as they arrive."""

    def __init__(self, sock):
        self.sock = sock
        self.buffer = bytearray()
        self.bytes = 0
        self.frame_bytes = 0  # of the frame messages, their WebSocket framing included
        self.frames = []  # (episode, step, receipt s, gateway receipt ms)

    def read(self):
        try:
            chunk = self.sock.recv(1 << 20)
        except BlockingIOError:
            return
        now = time.time()
        self.bytes += len(chunk)
        self.buffer += chunk
        while len(self.buffer) >= 2:
            opcode, length, at = self.buffer[0] & 0x0F, self.buffer[1] & 0x7F, 2
            if length == 126:
                if len(self.buffer) < 4:
                    return
                length, at = struct.unpack_from(">H", self.buffer, 2)[0], 4
            elif length == 127:
                if len(self.buffer) < 10:
                    return
                length, at = struct.unpack_from(">Q", self.buffer, 2)[0], 10
            if len(self.buffer) < at + length:
                return
            # Beast sends a message in frames of 4 KiB (a binary frame, then continuations):
            # the header is in the first; every frame's bytes count.
            if opcode == 2 and length >= HEADER.size:
                fields = HEADER.unpack_from(self.buffer, at)
                self.frames.append((fields[7], fields[8], now, fields[11]))
            if opcode in (0, 2):
                self.frame_bytes += at + length
            del self.buffer[:at + length]


def viewers_worker(host, port, world, count, seconds, queue):
    """Runs `count` viewers for `seconds`; puts their frames and byte counts on `queue`."""
    readers = [Reader(open_viewer(host, port, world)) for _ in range(count)]
    by_socket = {r.sock.fileno(): r for r in readers}
    end = time.time() + seconds
    while time.time() < end:
        ready, _, _ = select.select(list(by_socket), [], [], 0.05)
        for fd in ready:
            by_socket[fd].read()
    queue.put([(r.frames, r.frame_bytes) for r in readers])
    for r in readers:
        r.sock.close()


def run(args, server, encoding, viewers):
    web, url = start_gateway(args.pong_web, server, "--viewer-queue", str(args.viewer_queue))
    port = int(re.search(r":(\d+)/", url).group(1))
    client, world = create_world(server, encoding, args.rate)
    publish = PublishTimes(server, world)
    published = publish.times
    processes = min(args.processes, viewers)
    queue = multiprocessing.Queue()
    shares = [viewers // processes + (1 if i < viewers % processes else 0)
              for i in range(processes)]
    workers = [multiprocessing.Process(target=viewers_worker,
                                       args=("127.0.0.1", port, world, n,
                                             args.warmup + args.seconds, queue))
               for n in shares]
    for w in workers:
        w.start()
    time.sleep(args.warmup)
    cpu_start, wall_start = cpu_seconds(web.pid), time.time()
    results = [r for _ in workers for r in queue.get()]
    cpu, wall = cpu_seconds(web.pid) - cpu_start, time.time() - wall_start
    for w in workers:
        w.join()
    with urllib.request.urlopen("http://127.0.0.1:%d/api/stats" % port, timeout=10) as answer:
        stats = json.load(answer)
    publish.stop()
    web.terminate()
    web.wait()
    client.close_world(world)
    client.close()

    latencies, gateway_part, frames, total_bytes = [], [], 0, 0
    for viewer_frames, viewer_bytes in results:
        total_bytes += viewer_bytes
        frames += len(viewer_frames)
        for episode, step, received, gateway_ms in viewer_frames:
            if received < wall_start:
                continue  # the warm-up
            sent = published.get((episode, step))
            if sent is not None:
                latencies.append((received - sent) * 1000)
            gateway_part.append(received * 1000 - gateway_ms)
    latencies = np.array(latencies)
    return {"encoding": encoding, "viewers": viewers, "rate_hz": args.rate,
            "frames_per_viewer": frames / viewers, "paired": len(latencies),
            "p50_ms": float(np.percentile(latencies, 50)) if len(latencies) else None,
            "p99_ms": float(np.percentile(latencies, 99)) if len(latencies) else None,
            "gateway_p50_ms": float(np.percentile(gateway_part, 50)) if gateway_part else None,
            "gateway_p99_ms": float(np.percentile(gateway_part, 99)) if gateway_part else None,
            "cpu_percent_per_viewer": 100 * cpu / wall / viewers,
            "bytes_per_viewer_frame": total_bytes / max(frames, 1),
            "dropped": stats.get("frames_dropped")}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pong-server", required=True)
    parser.add_argument("--pong-web", required=True)
    parser.add_argument("--viewers", default="1,16,64")
    parser.add_argument("--encodings", default="packed,bytes,row-runs")
    parser.add_argument("--rate", type=float, default=60, help="the world's frames per second")
    parser.add_argument("--seconds", type=float, default=10, help="measured, per run")
    parser.add_argument("--warmup", type=float, default=2)
    parser.add_argument("--processes", type=int, default=4, help="viewer processes")
    parser.add_argument("--viewer-queue", type=int, default=8)
    args = parser.parse_args()
    print("| encoding | viewers | p50 ms | p99 ms | gateway p50 / p99 ms | frames/viewer | "
          "gateway CPU % per viewer | bytes per viewer per frame | dropped |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    with ServerProcess(args.pong_server) as server:
        for encoding in args.encodings.split(","):
            for viewers in (int(v) for v in args.viewers.split(",")):
                r = run(args, server, encoding, viewers)
                print("| %s | %d | %.2f | %.2f | %.2f / %.2f | %.0f | %.2f | %.0f | %s |" % (
                    r["encoding"], r["viewers"], r["p50_ms"], r["p99_ms"], r["gateway_p50_ms"],
                    r["gateway_p99_ms"], r["frames_per_viewer"], r["cpu_percent_per_viewer"],
                    r["bytes_per_viewer_frame"], r["dropped"]), flush=True)


if __name__ == "__main__":
    main()
