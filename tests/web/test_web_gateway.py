"""pong-web without a browser, against the real pong-server: a viewer that never reads loses
frames (the newest kept, the drops counted) while the gateway's memory stays bounded, the
server's world keeps its pace and the gateway serves on; a viewer that acknowledges what it
drew has at most a window of frames in flight and a bounded lag; a request naming another site
is refused."""

import base64
import json
import os
import socket
import struct
import subprocess
import time
import urllib.error
import urllib.parse
import urllib.request

import pong_client
from pong.v1 import pong_pb2

from conftest import WebProcess, binary, wait_for


def get_json(web, path):
    with urllib.request.urlopen(web.url + path, timeout=10) as response:
        return json.load(response)


def resident_bytes(pid):
    with open("/proc/%d/status" % pid) as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    raise AssertionError("no VmRSS for pid %d" % pid)


def upgrade(web, receive_buffer=4096, origin=None):
    """A WebSocket upgrade request to the gateway over a plain socket whose receive buffer is
    small, by hand (RFC 6455, no library); returns the socket and the reply's header."""
    address = urllib.parse.urlparse(web.url)
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, receive_buffer)
    sock.connect((address.hostname, address.port))
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall(("GET /ws HTTP/1.1\r\nHost: %s\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                  "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n%s\r\n"
                  % (address.netloc, key, "Origin: %s\r\n" % origin if origin else "")).encode())
    reply = b""
    while b"\r\n\r\n" not in reply:
        chunk = sock.recv(1)
        assert chunk, "the gateway closed the upgrade"
        reply += chunk
    return sock, reply


def open_websocket(web, receive_buffer=4096):
    sock, reply = upgrade(web, receive_buffer)
    assert reply.startswith(b"HTTP/1.1 101"), reply
    return sock


def send_text(sock, text):
    payload = text.encode()
    mask = os.urandom(4)
    assert len(payload) < 126
    sock.sendall(bytes([0x81, 0x80 | len(payload)]) + mask +
                 bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))


def read_message(sock):
    """One whole message from the gateway (RFC 6455; a server's frames are not masked):
    (opcode, payload); opcode 8 is the close."""
    def exactly(count):
        data = b""
        while len(data) < count:
            chunk = sock.recv(count - len(data))
            assert chunk, "the gateway closed the connection"
            data += chunk
        return data

    opcode, payload = None, b""
    while True:
        first, second = exactly(2)
        length = second & 0x7F
        if length == 126:
            length = struct.unpack(">H", exactly(2))[0]
        elif length == 127:
            length = struct.unpack(">Q", exactly(8))[0]
        payload += exactly(length)
        opcode = opcode or first & 0x0F
        if first & 0x80:
            return opcode, payload


def test_a_viewer_that_acks_what_it_drew_gets_a_bounded_lag_frames_skipped_and_counted(
        web, gt_server):
    window = 2  # pong-web's default --ack-window, per watched world
    with pong_client.Client(gt_server.endpoint) as client:
        world = client.create_world({}, seed=5, tick_rate_hz=60.0).world_id
        # Receive buffers large enough to hold seconds of frames: without acks, a slow reader
        # would find its frames there, ever older.
        viewer = open_websocket(web, receive_buffer=1 << 20)
        opcode, hello = read_message(viewer)
        assert opcode == 1 and json.loads(hello)["ack_window"] == window, hello
        send_text(viewer, json.dumps({"cmd": "ack", "frames": 0}))
        send_text(viewer, json.dumps({"cmd": "watch", "world": str(world)}))
        lags_ms, steps, start = [], [], time.time()
        while time.time() - start < 6:
            time.sleep(0.25)  # drawing, slowly
            viewer.settimeout(0.5)
            received = 0
            try:
                while True:
                    opcode, payload = read_message(viewer)
                    if opcode != 2:
                        continue
                    received += 1
                    steps.append(struct.unpack_from("<II", payload, 12))  # episode, step
                    received_ms = struct.unpack_from("<d", payload, 40)[0]
                    lags_ms.append(time.time() * 1000 - received_ms)
            except socket.timeout:
                pass
            assert received <= window, "%d frames in flight, more than the window" % received
            send_text(viewer, json.dumps({"cmd": "ack", "frames": received}))
        viewer.settimeout(None)
        stats = get_json(web, "api/stats")["viewers"][0]
        viewer.close()
    assert len(steps) >= 6, "the viewer got frames all along: %r" % steps
    assert stats["acks"] and stats["in_flight"] <= window, stats
    # Frames were skipped for it (the newest sent each time), and counted.
    skips = sum(1 for (e0, s0), (e1, s1) in zip(steps, steps[1:]) if (e1, s1) != (e0, s0 + 1))
    assert skips >= len(steps) // 3, steps
    assert stats["dropped"] > 0, stats
    # Its lag is about one read (0.25 s of drawing, 0.5 s of waiting for more), not the
    # seconds of frames a slow reader's buffers would hold: bounded by the window.
    assert max(lags_ms[2:]) < 2500, lags_ms


def test_a_viewer_that_never_reads_loses_frames_not_the_gateway_memory(web, gt_server):
    with pong_client.Client(gt_server.endpoint) as client:
        # 1,000 frames/s of 60,000 bytes each: far more than a viewer that never reads takes.
        world = client.create_world({}, seed=4, encoding=pong_pb2.FRAME_ENCODING_BYTES,
                                    tick_rate_hz=1000.0).world_id
        slow = open_websocket(web)
        send_text(slow, json.dumps({"cmd": "watch", "world": str(world)}))

        def slow_viewer():
            viewers = get_json(web, "api/stats")["viewers"]
            return viewers[0] if viewers and viewers[0]["dropped"] > 2000 else None

        start_step = client.list_worlds().worlds[0].step
        viewer = wait_for(slow_viewer, "the viewer that does not read to lose 2,000 frames",
                          timeout_s=60)
        rss = resident_bytes(web.process.pid)
        time.sleep(2)
        later = get_json(web, "api/stats")
        assert later["viewers"][0]["dropped"] > viewer["dropped"], "frames are still dropped"
        assert later["frames_received"] > 2000, "the gateway keeps reading the server's stream"
        grown = resident_bytes(web.process.pid) - rss
        assert grown < 16 << 20, "the gateway grew by %d bytes while dropping" % grown
        assert resident_bytes(web.process.pid) < 200 << 20
        # The world keeps its pace: the server never waits for the gateway's viewers.
        worlds = get_json(web, "api/worlds")["worlds"]
        assert worlds and worlds[0]["id"] == str(world)
        end_step = client.list_worlds().worlds[0].step
        assert end_step != start_step
        slow.close()


def test_a_request_with_another_sites_name_is_refused(web):
    address = urllib.parse.urlparse(web.url)
    request = urllib.request.Request(web.url, headers={"Host": "attacker.example:%d"
                                                       % address.port})
    try:
        urllib.request.urlopen(request, timeout=10)
        raise AssertionError("a loopback gateway answered a non-loopback Host")
    except urllib.error.HTTPError as error:
        assert error.code == 403
        assert b"listens on loopback" in error.read()
    sock, reply = upgrade(web, origin="http://attacker.example")
    sock.close()
    assert reply.startswith(b"HTTP/1.1 403"), "a WebSocket from another origin: %r" % reply
    sock, reply = upgrade(web, origin=web.url.rstrip("/"))
    sock.close()
    assert reply.startswith(b"HTTP/1.1 101"), "the page's own origin: %r" % reply


def test_with_log_format_json_every_line_pong_web_writes_is_a_json_object(gt_server):
    def parsed(text):
        lines = [json.loads(line) for line in text.splitlines()]
        for line in lines:
            assert set(line) == {"time", "level", "logger", "message"}, line
            assert line["logger"] == "pong-web" and line["time"].endswith("Z"), line
        return lines

    web = WebProcess(gt_server, ["--log-format", "json"])
    web.close()
    lines = parsed(web.startup + web.process.stderr.read())
    assert lines[0]["level"] == "info" and lines[0]["message"].startswith("serving http://")
    assert lines[-1]["message"] == "stopping"
    refused = subprocess.run([binary("PONG_WEB"), "--server", gt_server.endpoint, "--stream",
                              gt_server.stream_endpoint, "--listen", "0.0.0.0:0",
                              "--log-format", "json"], stderr=subprocess.PIPE, text=True,
                             timeout=30)
    assert refused.returncode == 1
    (line,) = parsed(refused.stderr)
    assert line["level"] == "error" and "not a loopback address" in line["message"], line
