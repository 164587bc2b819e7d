"""What pong-web's benchmarks (web_latency.py, web_paint_latency.py) share: a fresh pong-web
before a running pong-server, a real-time world in a frame encoding, the gateway's CPU time,
and the publish time of every frame of the world as a plain ZeroMQ subscriber of the server's
stream receives it (the hop the gateway's own subscription takes)."""

import os
import re
import subprocess
import threading
import time

import zmq

import pong_client
from pong.v1 import pong_pb2

ENCODINGS = {"packed": pong_pb2.FRAME_ENCODING_PACKED_BITS,
             "bytes": pong_pb2.FRAME_ENCODING_BYTES,
             "row-runs": pong_pb2.FRAME_ENCODING_ROW_RUNS}


def start_gateway(pong_web, server, *flags):
    """pong-web on a free loopback port before `server`, with `flags`; returns the process and
    its page's URL ("http://127.0.0.1:PORT/")."""
    web = subprocess.Popen([pong_web, "--server", server.endpoint, "--stream",
                            server.stream_endpoint, "--listen", "127.0.0.1:0", *flags],
                           stderr=subprocess.PIPE, text=True)
    line = web.stderr.readline()
    return web, re.search(r"serving (http://\S+/)", line).group(1)


def create_world(server, encoding, rate):
    """A client of `server` and a real-time world of it at `rate` frames/s in `encoding` (a key
    of ENCODINGS), reset; returns (client, world id)."""
    client = pong_client.Client(server.endpoint)
    world = client.create_world({}, seed=1, encoding=ENCODINGS[encoding],
                                tick_rate_hz=rate).world_id
    client.reset(world)
    return client, world


def cpu_seconds(pid):
    """User + system CPU seconds of process `pid` (/proc/PID/stat)."""
    with open("/proc/%d/stat" % pid) as stat:
        fields = stat.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class PublishTimes:
    """`times[(episode, step)]`: when each frame of `world` reached a plain subscriber of
    `server`'s stream (time.time()), from construction until stop()."""

    def __init__(self, server, world):
        self.times = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(server, world), daemon=True)
        self._thread.start()

    def _run(self, server, world):
        sub = zmq.Context.instance().socket(zmq.SUB)
        sub.setsockopt(zmq.RCVTIMEO, 100)
        sub.setsockopt_string(zmq.SUBSCRIBE, "world/%d/" % world)
        sub.connect(server.stream_endpoint)
        frame = pong_pb2.StreamFrame()
        while not self._stop.is_set():
            try:
                parts = sub.recv_multipart()
            except zmq.Again:
                continue
            now = time.time()
            frame.ParseFromString(parts[-1])
            self.times[(frame.observation.episode, frame.observation.step)] = now
        sub.close(linger=0)

    def stop(self):
        self._stop.set()
        self._thread.join()
