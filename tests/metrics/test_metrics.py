"""The /metrics endpoint (metrics/metrics_server.h) over real sockets: what it serves parses
with Debian's python3-prometheus-client (text format 0.0.4), moves when the metrics do, and
bad input gets an HTTP error or a closed connection while good scrapes keep working; and
bootstrap-agent experiment --metrics serves a run's progress while it runs."""

import http.client
import os
import socket
import subprocess
import time
import urllib.parse
import urllib.request

import pytest
from prometheus_client.parser import text_string_to_metric_families


def binary(variable):
    path = os.environ.get(variable)
    if not path or not os.access(path, os.X_OK):
        pytest.fail("%s must name an executable (got %r); run the tests through ctest"
                    % (variable, path))
    return path


@pytest.fixture
def demo():
    process = subprocess.Popen([binary("PONG_METRICS_DEMO")], stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, text=True)
    url = process.stdout.readline().strip()
    assert url.startswith("http://127.0.0.1:"), url
    yield process, url
    process.stdin.close()
    process.wait(timeout=10)


def scrape(url):
    with urllib.request.urlopen(url, timeout=10) as response:
        assert response.status == 200
        assert response.headers["Content-Type"] == "text/plain; version=0.0.4; charset=utf-8"
        return {family.name: family
                for family in text_string_to_metric_families(response.read().decode())}


def sample(families, family, name, **labels):
    for s in families[family].samples:
        if s.name == name and all(s.labels.get(k) == v for k, v in labels.items()):
            return s.value
    raise KeyError((name, labels))


def test_every_metric_kind_parses_with_its_type_help_and_escapes(demo):
    _, url = demo
    families = scrape(url)
    assert families["pong_demo_requests"].type == "counter"
    assert sample(families, "pong_demo_requests", "pong_demo_requests_total", type="reset",
                  code="not_found") == 0
    assert families["pong_demo_worlds"].type == "gauge"
    assert families["pong_demo_worlds"].documentation == "Worlds open\nnow, a \\ in help"
    assert sample(families, "pong_demo_worlds", "pong_demo_worlds") == 3
    assert families["pong_demo_label_escapes"].samples[0].labels["value"] == "a\"b\\c\nd"
    assert families["pong_demo_handling_seconds"].type == "histogram"


def test_the_metrics_move_when_observed(demo):
    process, url = demo
    for value in ("0.0005", "0.05", "7"):
        process.stdin.write(value + "\n")
        process.stdin.flush()
        assert process.stdout.readline().strip() == "ok"
    families = scrape(url)
    assert sample(families, "pong_demo_requests", "pong_demo_requests_total", type="step") == 3
    histogram = "pong_demo_handling_seconds"
    assert sample(families, histogram, histogram + "_bucket", le="0.001") == 1
    assert sample(families, histogram, histogram + "_bucket", le="0.1") == 2
    assert sample(families, histogram, histogram + "_bucket", le="+Inf") == 3
    assert sample(families, histogram, histogram + "_count") == 3
    assert sample(families, histogram, histogram + "_sum") == pytest.approx(7.0505)


def request(url, method="GET", path="/metrics", headers=None):
    parsed = urllib.parse.urlparse(url)
    connection = http.client.HTTPConnection(parsed.hostname, parsed.port, timeout=10)
    connection.request(method, path, headers=headers or {})
    response = connection.getresponse()
    body = response.read()
    connection.close()
    return response, body


def test_bad_paths_methods_and_headers_get_http_errors(demo):
    _, url = demo
    assert request(url, path="/")[0].status == 404
    assert request(url, path="/metrics/../secret")[0].status == 404
    response, _ = request(url, method="POST")
    assert response.status == 405 and response.headers["Allow"] == "GET, HEAD"
    assert request(url, method="DELETE")[0].status == 405
    assert request(url, headers={"X-Huge": "a" * 20000})[0].status == 431
    response, body = request(url, method="HEAD")
    assert response.status == 200 and body == b""
    assert int(response.headers["Content-Length"]) > 0
    scrape(url)  # still serving


def raw(url, data, wait=0.0):
    """Sends `data` on a raw socket; what comes back before the server closes it."""
    parsed = urllib.parse.urlparse(url)
    with socket.create_connection((parsed.hostname, parsed.port), timeout=10) as s:
        s.sendall(data)
        if wait:
            time.sleep(wait)
        chunks = []
        while True:
            chunk = s.recv(65536)
            if not chunk:
                return b"".join(chunks)
            chunks.append(chunk)


def test_garbage_gets_400_and_a_slow_client_is_closed(demo):
    _, url = demo
    assert raw(url, b"\x00\x01garbage\r\n\r\n").startswith(b"HTTP/1.1 400")
    assert raw(url, b"GET /metrics HTTP/1.1\r\nContent-Length: 5\r\n\r\nhello").startswith(
        b"HTTP/1.1 400")
    started = time.monotonic()
    assert raw(url, b"GET /metrics HTTP/1.1\r\nHost: x\r\n") == b""  # never finishes its header
    assert time.monotonic() - started < 8  # closed at the demo's 1 s timeout
    scrape(url)


def test_silent_connections_do_not_stop_scrapes(demo):
    _, url = demo
    parsed = urllib.parse.urlparse(url)
    idle = [socket.create_connection((parsed.hostname, parsed.port)) for _ in range(4)]
    try:
        scrape(url)
    finally:
        for s in idle:
            s.close()


def test_the_experiment_serves_its_progress_while_it_runs(tmp_path):
    process = subprocess.Popen(
        [binary("BOOTSTRAP_AGENT"), "experiment", "fig5", "--trials", "16", "--no-progress",
         "--no-plots", "--out", str(tmp_path / "fig5"), "--metrics", "127.0.0.1:0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = None
    for line in process.stdout:
        if line.startswith("metrics at "):
            url = line.split()[-1]
            break
    assert url, process.stderr.read()
    seen_steps, seen_done = [], []
    while process.poll() is None:
        try:
            families = scrape(url)
        except OSError:
            break  # the run ended between poll() and the scrape
        steps = sample(families, "pong_experiment_steps", "pong_experiment_steps_total",
                       experiment="fig5")
        units = sample(families, "pong_experiment_units", "pong_experiment_units")
        done = sample(families, "pong_experiment_units_done", "pong_experiment_units_done_total")
        assert 0 <= done <= units  # units is 0 until the trials start
        assert sample(families, "pong_build_info", "pong_build_info",
                      program="bootstrap-agent") == 1
        seen_steps.append(steps)
        seen_done.append(done)
        time.sleep(0.05)
    process.communicate(timeout=300)
    assert process.returncode == 0
    assert seen_steps == sorted(seen_steps) and seen_done == sorted(seen_done)
    assert max(seen_steps) > 0, "no scrape saw the run move"


def test_pong_server_serves_its_statistics_and_keeps_serving_under_bad_scrapes():
    import pong_client
    from pong_client.server_process import ServerProcess
    with ServerProcess(binary("PONG_SERVER"), ["--metrics", "127.0.0.1:0"]) as server:
        url = server.metrics_url
        assert url and url.startswith("http://127.0.0.1:")
        before = scrape(url)
        assert sample(before, "pong_build_info", "pong_build_info", program="pong-server") == 1
        with pong_client.PongEnv(server.endpoint, seed=1) as env:
            env.reset()
            for _ in range(5):
                env.step(pong_client.STEADY)
            assert request(url, method="POST")[0].status == 405
            assert raw(url, b"\x00garbage\r\n\r\n").startswith(b"HTTP/1.1 400")
            env.step(pong_client.STEADY)  # the request path is unaffected
        after = scrape(url)
        assert sample(after, "pong_world_steps", "pong_world_steps_total") == 6
        assert sample(after, "pong_worlds_created", "pong_worlds_created_total") == 1
        assert sample(after, "pong_server_requests", "pong_server_requests_total") > sample(
            before, "pong_server_requests", "pong_server_requests_total")


def test_log_format_json_gives_one_json_object_per_line():
    import json
    from pong_client.server_process import ServerProcess
    with ServerProcess(binary("PONG_SERVER"), ["--log-format", "json", "--log-level", "info",
                                               "--metrics", "127.0.0.1:0"]) as server:
        server.stop()  # its shutdown line too
        with open(server.log_path) as f:
            lines = [line for line in f.read().splitlines() if line.strip()]
    assert len(lines) >= 2, "pong-server logs its start and its shutdown at info"
    for line in lines:
        record = json.loads(line)
        assert set(record) == {"time", "level", "logger", "message"}
        assert record["time"].endswith("Z")


def series(families, family, name, **labels):
    """The value of one series, 0 when it is absent."""
    try:
        return sample(families, family, name, **labels)
    except KeyError:
        return 0


def handled(families, type_, code):
    return series(families, "pong_server_requests_handled", "pong_server_requests_handled_total",
                  type=type_, code=code)


def eventually(url, check, what, timeout=10.0):
    """Scrapes until check(families) holds (the socket monitor is read every 10 ms, the
    subscriptions every 10 ms); the last scrape."""
    deadline = time.monotonic() + timeout
    while True:
        families = scrape(url)
        if check(families):
            return families
        assert time.monotonic() < deadline, "%s: not within %.0f s" % (what, timeout)
        time.sleep(0.02)


def test_pong_server_counts_requests_by_type_and_code_worlds_frames_and_connections():
    import pong_client
    from pong.v1 import pong_pb2
    from pong_client.errors import PongError
    from pong_client.server_process import ServerProcess
    with ServerProcess(binary("PONG_SERVER"), ["--metrics", "127.0.0.1:0"]) as server:
        url = server.metrics_url
        before = scrape(url)
        assert handled(before, "create_world", "INVALID_ARGUMENT") == 0
        assert sample(before, "pong_server_connections", "pong_server_connections") == 0
        with pong_client.Client(server.endpoint) as client:
            with pytest.raises(PongError) as bad:
                client.create_world({"pixel_noise": 0.9})  # out of [0, 0.5]
            assert bad.value.code == pong_pb2.ERROR_CODE_INVALID_ARGUMENT
            world = client.create_world(seed=3).world_id
            with pytest.raises(PongError):
                client.step(world + 1000, pong_pb2.ACTION_UP)  # no such world
            client.reset(world)
            for _ in range(3):
                client.step(world, pong_pb2.ACTION_UP)
            mid = scrape(url)
            assert handled(mid, "handshake", "OK") == 1
            assert handled(mid, "create_world", "INVALID_ARGUMENT") == 1
            assert handled(mid, "create_world", "OK") == 1
            assert handled(mid, "step", "OK") == 3
            assert handled(mid, "step", "NOT_FOUND") == 1
            assert sample(mid, "pong_server_requests_started", "pong_server_requests_started_total",
                          type="step") == 4
            histogram = "pong_server_request_handling_seconds"
            assert sample(mid, histogram, histogram + "_count", type="step") == 4
            assert sample(mid, histogram, histogram + "_bucket", type="step", le="+Inf") == 4
            assert sample(mid, histogram, histogram + "_sum", type="step") > 0
            assert sample(mid, "pong_worlds_active", "pong_worlds_active") == 1
            assert sample(mid, "pong_worlds_created", "pong_worlds_created_total") == 1
            assert sample(mid, "pong_server_connections", "pong_server_connections") == 1
            assert sample(mid, "pong_server_thread_cpu_seconds",
                          "pong_server_thread_cpu_seconds_total", thread="0") > 0

            # A spectator of the world: a connection of the stream, and the frames it gets.
            with pong_client.StreamSubscriber(server.stream_endpoint, world) as spectator:
                eventually(url, lambda f: sample(f, "pong_stream_spectators",
                                                 "pong_stream_spectators") == 1,
                           "the spectator's connection")
                frame = None
                deadline = time.monotonic() + 10
                while frame is None and time.monotonic() < deadline:
                    client.step(world, pong_pb2.ACTION_DOWN)  # until its subscription is read
                    frame = spectator.next(50)
                assert frame is not None, "the spectator got no frame"
                published = sample(scrape(url), "pong_stream_frames_published",
                                   "pong_stream_frames_published_total")
                assert published >= 1
            eventually(url, lambda f: sample(f, "pong_stream_spectators",
                                             "pong_stream_spectators") == 0,
                       "the spectator's disconnect")
            client.close_world(world)
            after = scrape(url)
            assert sample(after, "pong_worlds_active", "pong_worlds_active") == 0
            assert sample(after, "pong_worlds_closed", "pong_worlds_closed_total") == 1
        eventually(url, lambda f: sample(f, "pong_server_connections",
                                         "pong_server_connections") == 0 and
                   sample(f, "pong_server_disconnects", "pong_server_disconnects_total") == 1,
                   "the client's disconnect")


def test_a_sharded_server_counts_a_batch_over_its_threads_once():
    import pong_client
    from pong.v1 import pong_pb2
    from pong_client.client import reset_item, step_item
    from pong_client.server_process import ServerProcess
    with ServerProcess(binary("PONG_SERVER"), ["--threads", "3", "--metrics",
                                               "127.0.0.1:0"]) as server:
        with pong_client.Client(server.endpoint) as client:
            worlds = [client.create_world(seed=s).world_id for s in range(3)]  # one per shard
            client.run_batch([reset_item(w) for w in worlds])
            client.run_batch([step_item(w, pong_pb2.ACTION_UP) for w in worlds])
            client.run_batch([step_item(worlds[0], pong_pb2.ACTION_UNSPECIFIED)])  # an item error
        families = scrape(server.metrics_url)
        assert handled(families, "batch", "OK") == 3  # item errors are in the items
        assert sample(families, "pong_server_requests_started",
                      "pong_server_requests_started_total", type="batch") == 3
        histogram = "pong_server_request_handling_seconds"
        assert sample(families, histogram, histogram + "_count", type="batch") == 3
        assert sample(families, "pong_world_steps", "pong_world_steps_total") == 3
        threads = {s.labels["thread"] for s in
                   families["pong_server_thread_cpu_seconds"].samples}
        assert threads == {"0", "1", "2"}


def test_a_refused_curve_key_moves_the_authentication_failures(tmp_path):
    import pong_client
    from pong_client.errors import PongTimeout
    from pong_client.server_process import ServerProcess
    for name in ("server", "alice", "mallory"):
        result = subprocess.run([binary("PONG_KEYGEN"), str(tmp_path / name)],
                                capture_output=True, text=True, timeout=30)
        assert result.returncode == 0, result.stderr
    args = ["--curve-secret-key", str(tmp_path / "server.key"),
            "--authorized-keys", str(tmp_path / "alice.pub"), "--metrics", "127.0.0.1:0"]
    with ServerProcess(binary("PONG_SERVER"), args) as server:
        url = server.metrics_url
        server_key = str(tmp_path / "server.pub")
        with pong_client.Client(server.endpoint, server_public_key=server_key,
                                client_secret_key=str(tmp_path / "alice.key")) as client:
            client.list_worlds()
        with pytest.raises(PongTimeout):
            pong_client.Client(server.endpoint, timeout_ms=500, server_public_key=server_key,
                               client_secret_key=str(tmp_path / "mallory.key"))
        families = eventually(
            url, lambda f: series(f, "pong_server_handshake_failures",
                                  "pong_server_handshake_failures_total", socket="request",
                                  reason="auth") >= 1, "the refused key")
        assert handled(families, "handshake", "OK") == 1  # alice's; mallory's never arrived
