"""pong-conformance passes against the project's own server (with and without ground truth),
fails without hanging where nothing answers, and names the one behaviour a server gets wrong."""

import re
import subprocess
import threading

import pytest
import zmq
from google.protobuf.message import DecodeError

from pong.v1 import pong_pb2
from pong_client.server_process import ServerProcess

from conftest import binary


def conformance(*args, timeout=240):
    return subprocess.run([binary("PONG_CONFORMANCE"), *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("extra", [[], ["--ground-truth"]])
def test_own_server_passes_every_check(extra):
    with ServerProcess(binary("PONG_SERVER"), ["--max-worlds", "16", *extra]) as server:
        result = conformance("--server", server.endpoint, "--stream", server.stream_endpoint,
                             "--max-worlds", "16")
    lines = result.stdout.splitlines()
    print(result.stdout)
    assert lines[-1] == "%d passed, 0 failed" % (len(lines) - 1), lines[-1]
    assert [line for line in lines[:-1] if not line.startswith("PASS ")] == []
    assert result.returncode == 0
    assert len(lines) - 1 >= 31, "every check ran and passed"
    for name in ("handshake.version_mismatch", "errors.malformed", "errors.too_large",
                 "determinism.same_seed", "stream.lockstep_frames", "ground_truth",
                 "limits.max_worlds"):
        assert "PASS " + name in lines


def test_world_limit_is_enforced():
    with ServerProcess(binary("PONG_SERVER"), ["--max-worlds", "6"]) as server:
        result = conformance("--server", server.endpoint, "--max-worlds", "6")
    assert result.returncode == 0, result.stdout
    assert "PASS limits.max_worlds" in result.stdout.splitlines()
    # Claiming a higher limit than the server's fails that check.
    with ServerProcess(binary("PONG_SERVER"), ["--max-worlds", "6"]) as server:
        result = conformance("--server", server.endpoint, "--max-worlds", "7")
    assert result.returncode == 1
    assert [line.split(":")[0] for line in result.stdout.splitlines()
            if line.startswith("FAIL")] == ["FAIL limits.max_worlds"]


def test_unanswered_endpoint_fails_every_check(dead_endpoint):
    result = conformance("--server", dead_endpoint, "--timeout-ms", "100", timeout=60)
    assert result.returncode != 0
    summary = result.stdout.splitlines()[-1]
    assert re.fullmatch(r"0 passed, \d+ failed, \d+ skipped", summary), summary


class LyingProxy:
    """Relays requests to a real server but answers a wrong-version Handshake with success,
    as a server that ignores versions would: the suite must single that out."""

    def __init__(self, backend):
        self._context = zmq.Context()
        self._front = self._context.socket(zmq.ROUTER)
        port = self._front.bind_to_random_port("tcp://127.0.0.1")
        self.endpoint = "tcp://127.0.0.1:%d" % port
        self._back = self._context.socket(zmq.DEALER)
        self._back.connect(backend)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        waiting = []  # (envelope, lie) per relayed request: the server answers in order
        poller = zmq.Poller()
        poller.register(self._front, zmq.POLLIN)
        poller.register(self._back, zmq.POLLIN)
        while not self._stop.is_set():
            for socket, _ in poller.poll(50):
                if socket is self._front:
                    *envelope, body = self._front.recv_multipart()
                    request = pong_pb2.Request()
                    lie = None
                    try:
                        request.ParseFromString(body)
                        if (request.WhichOneof("kind") == "handshake"
                                and request.handshake.protocol_version != 1):
                            lie = pong_pb2.Response(request_id=request.request_id)
                            lie.handshake.protocol_version = pong_pb2.PROTOCOL_VERSION_1
                    except DecodeError:  # not a Request: relay as is
                        pass
                    waiting.append((envelope, lie))
                    self._back.send(body)
                else:
                    body = self._back.recv()
                    envelope, lie = waiting.pop(0)
                    self._front.send_multipart(
                        [*envelope, lie.SerializeToString() if lie else body])

    def close(self):
        self._stop.set()
        self._thread.join()
        self._front.close(0)
        self._back.close(0)
        self._context.term()


def test_suite_pinpoints_a_server_that_ignores_the_version(server):
    proxy = LyingProxy(server.endpoint)
    try:
        result = conformance("--server", proxy.endpoint, "--stream", server.stream_endpoint)
    finally:
        proxy.close()
    lines = result.stdout.splitlines()
    assert result.returncode == 1
    failed = [line for line in lines if line.startswith("FAIL ")]
    assert len(failed) == 1 and failed[0].startswith("FAIL handshake.version_mismatch:"), failed
    assert lines[-1] == "%d passed, 1 failed, 1 skipped" % (len(lines) - 3)
    assert "SKIP limits.max_worlds (no --max-worlds given)" in lines
