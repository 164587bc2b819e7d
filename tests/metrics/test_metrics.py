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
