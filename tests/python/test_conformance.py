"""pong-conformance passes against the project's own server (with and without ground truth)
and fails, without hanging, against an endpoint where nothing answers."""

import re
import subprocess

import pytest

from conftest import binary


def conformance(*args, timeout=240):
    return subprocess.run([binary("PONG_CONFORMANCE"), *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("fixture", ["server", "gt_server"])
def test_own_server_passes_every_check(fixture, request):
    server = request.getfixturevalue(fixture)
    result = conformance("--server", server.endpoint, "--stream", server.stream_endpoint)
    lines = result.stdout.splitlines()
    print(result.stdout)
    summary = re.fullmatch(r"(\d+) passed, (\d+) failed(, \d+ skipped)?", lines[-1])
    assert summary, lines[-1]
    assert [line for line in lines[:-1] if not line.startswith(("PASS ", "SKIP "))] == []
    assert int(summary.group(2)) == 0 and result.returncode == 0
    assert int(summary.group(1)) == len(lines) - 1 >= 30, "every check ran and passed"
    for name in ("handshake.version_mismatch", "errors.malformed", "errors.too_large",
                 "determinism.same_seed", "stream.lockstep_frames", "ground_truth"):
        assert "PASS " + name in lines


def test_unanswered_endpoint_fails_every_check(dead_endpoint):
    result = conformance("--server", dead_endpoint, "--timeout-ms", "100", timeout=60)
    assert result.returncode != 0
    summary = result.stdout.splitlines()[-1]
    assert re.fullmatch(r"0 passed, \d+ failed, \d+ skipped", summary), summary
