"""CURVE end to end with the Python client and the tools: keys from pong-keygen, a server that
admits only authorized keys, the clear error for a refused key within the timeout, the
conformance suite over CURVE, and the refusal of a plain bind the network could reach."""

import json
import os
import stat
import subprocess
import time

import pytest

import pong_client
from pong_client.server_process import ServerProcess

from conftest import binary


@pytest.fixture
def keys(tmp_path):
    """pong-keygen pairs server, alice, mallory; alice's public key is authorized."""
    for name in ("server", "alice", "mallory"):
        result = subprocess.run([binary("PONG_KEYGEN"), str(tmp_path / name)],
                                capture_output=True, text=True, timeout=30)
        assert result.returncode == 0, result.stderr
    authorized = tmp_path / "authorized"
    authorized.write_text("# the clients this server admits\n" +
                          (tmp_path / "alice.pub").read_text())
    return tmp_path


@pytest.fixture
def curve_server(keys):
    args = ["--curve-secret-key", str(keys / "server.key"),
            "--authorized-keys", str(keys / "authorized"), "--max-worlds", "16"]
    with ServerProcess(binary("PONG_SERVER"), args) as process:
        yield process


def test_keygen_writes_a_private_secret_key_and_a_public_key(keys):
    secret = (keys / "alice.key").read_text()
    public = (keys / "alice.pub").read_text()
    assert len(secret) == 41 and secret.endswith("\n")
    assert len(public.strip()) == 40
    assert stat.S_IMODE(os.stat(keys / "alice.key").st_mode) == 0o600
    again = subprocess.run([binary("PONG_KEYGEN"), str(keys / "alice")], capture_output=True,
                           text=True, timeout=30)
    assert again.returncode != 0 and "never overwritten" in again.stderr
    assert (keys / "alice.key").read_text() == secret


@pytest.mark.parametrize("as_text", [False, True])
def test_authorized_key_steps_over_curve(keys, curve_server, as_text):
    server_key = keys / "server.pub"
    client_key = keys / "alice.key"
    if as_text:  # the Z85 text itself instead of the file's path
        server_key, client_key = server_key.read_text().strip(), client_key.read_text().strip()
    with pong_client.Client(curve_server.endpoint, server_public_key=server_key,
                            client_secret_key=client_key) as client:
        assert client.server_info.authenticated
        world = client.create_world(seed=5).world_id
        client.reset(world)
        assert client.step(world, pong_client.WIRE_ACTIONS[pong_client.UP]).step == 1


@pytest.mark.parametrize("server_key,client_key", [("mallory.pub", "alice.key"),
                                                   ("server.pub", "mallory.key")])
def test_refused_key_gets_the_clear_error_within_the_timeout(keys, curve_server, server_key,
                                                             client_key):
    start = time.monotonic()
    with pytest.raises(pong_client.PongTimeout) as error:
        pong_client.Client(curve_server.endpoint, timeout_ms=500,
                           server_public_key=keys / server_key,
                           client_secret_key=keys / client_key)
    assert time.monotonic() - start < 3
    assert "authentication failed or server unreachable at %s" % curve_server.endpoint \
        in str(error.value)


def test_plain_client_is_refused(curve_server):
    with pytest.raises(pong_client.PongTimeout):
        pong_client.Client(curve_server.endpoint, timeout_ms=500)


def test_stream_needs_keys(keys, curve_server):
    with pong_client.Client(curve_server.endpoint, server_public_key=keys / "server.pub",
                            client_secret_key=keys / "alice.key") as client:
        world = client.create_world(seed=2).world_id
        watched = pong_client.StreamSubscriber(curve_server.stream_endpoint, world,
                                               server_public_key=keys / "server.pub",
                                               client_secret_key=keys / "alice.key")
        plain = pong_client.StreamSubscriber(curve_server.stream_endpoint, world)
        with watched, plain:
            got_watched = got_plain = False
            client.reset(world)
            for _ in range(100):
                obs = client.step(world, pong_client.WIRE_ACTIONS[pong_client.STEADY])
                if obs.terminated or obs.truncated:
                    client.reset(world)
                got_watched |= watched.next(20) is not None
                got_plain |= plain.next(1) is not None
            assert got_watched
            assert not got_plain


def test_conformance_suite_passes_over_curve(keys, curve_server):
    result = subprocess.run(
        [binary("PONG_CONFORMANCE"), "--server", curve_server.endpoint,
         "--stream", curve_server.stream_endpoint,
         "--server-public-key", str(keys / "server.pub"),
         "--client-secret-key", str(keys / "alice.key"), "--max-worlds", "16"],
        capture_output=True, text=True, timeout=240)
    print(result.stdout)
    lines = result.stdout.splitlines()
    assert result.returncode == 0
    assert lines[-1] == "%d passed, 0 failed" % (len(lines) - 1)
    assert len(lines) - 1 >= 31, "every check ran and passed"


def test_non_loopback_bind_needs_curve_or_insecure(tmp_path):
    ready = tmp_path / "ready.json"
    command = [binary("PONG_SERVER"), "--bind", "tcp://0.0.0.0:*", "--stream", "",
               "--ready-file", str(ready)]
    refused = subprocess.run(command, capture_output=True, text=True, timeout=30)
    assert refused.returncode == 1
    message = refused.stdout + refused.stderr  # spdlog logs to standard output
    assert "--curve-secret-key" in message and "--insecure" in message
    assert not ready.exists()
    accepted = subprocess.Popen(command + ["--insecure"], stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 10
        while not ready.exists():
            assert accepted.poll() is None, "pong-server --insecure exited"
            assert time.monotonic() < deadline, "no ready file"
            time.sleep(0.02)
        assert json.loads(ready.read_text())["endpoint"].startswith("tcp://0.0.0.0:")
    finally:
        accepted.terminate()
        accepted.wait(timeout=10)
