"""pong-web beyond loopback: TLS (--tls-cert, --tls-key) and an access token (--token-file),
against the real pong-server. A non-loopback --listen without both is refused (or served with
a warning under --insecure); with both, a request without the token gets 401 over HTTPS and
the WebSocket upgrade too, and a session with it works: Python's ssl checks the certificate
and the token, and headless Chromium opens the page once with ?token=, then lists a world and
streams its frames over WSS with the cookie it was given."""

import json
import os
import socket
import ssl
import subprocess
import urllib.error
import urllib.request

import pytest

import pong_client

from conftest import WebProcess, binary, wait_for

TOKEN = "0123456789abcdef-test-token"


@pytest.fixture
def tls_files(tmp_path):
    """A self-signed certificate for 127.0.0.1 and localhost, its key and a token file."""
    cert, key, token = tmp_path / "cert.pem", tmp_path / "key.pem", tmp_path / "token"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=localhost", "-addext",
                    "subjectAltName=IP:127.0.0.1,DNS:localhost", "-keyout", str(key), "-out",
                    str(cert)], check=True, capture_output=True)
    token.write_text(TOKEN + "\n")
    return cert, key, token


def refused(server, args):
    result = subprocess.run([binary("PONG_WEB"), "--server", server.endpoint, "--stream",
                             server.stream_endpoint, *args], capture_output=True, text=True,
                            timeout=30)
    assert result.returncode == 1, result.stderr
    return result.stderr


def test_a_network_address_needs_tls_and_a_token(gt_server, tls_files, tmp_path):
    cert, key, token = tls_files
    anywhere = ["--listen", "0.0.0.0:0"]
    message = refused(gt_server, anywhere)
    assert "needs TLS (--tls-cert and --tls-key) and an access token (--token-file)" in message
    assert "(TLS is given, the token is not)" in refused(
        gt_server, anywhere + ["--tls-cert", str(cert), "--tls-key", str(key)])
    assert "(the token is given, TLS is not)" in refused(gt_server, anywhere + ["--token-file",
                                                                               str(token)])
    short = tmp_path / "short"
    short.write_text("abc")
    assert "the token must be 16 or more" in refused(gt_server, ["--token-file", str(short)])
    assert "--tls-key" in refused(gt_server, ["--tls-cert", str(cert)])
    assert "--tls-key" in refused(gt_server, ["--tls-cert", str(cert), "--tls-key", str(cert)])


def test_a_tls_and_token_session(gt_server, tls_files, browser, artifacts):
    cert, key, token = tls_files
    web = WebProcess(gt_server, ["--tls-cert", str(cert), "--tls-key", str(key), "--token-file",
                                 str(token)], listen="0.0.0.0:0")
    try:
        assert "WARNING" not in web.startup and "access token required" in web.startup
        url = web.url.replace("0.0.0.0", "127.0.0.1")
        assert url.startswith("https://")
        context = ssl.create_default_context(cafile=str(cert))

        with pytest.raises(urllib.error.HTTPError) as missing:
            urllib.request.urlopen(url + "api/worlds", context=context, timeout=10)
        assert missing.value.code == 401 and b"access token" in missing.value.read()
        wrong = urllib.request.Request(url + "api/worlds",
                                       headers={"Authorization": "Bearer " + "x" * len(TOKEN)})
        with pytest.raises(urllib.error.HTTPError) as bad:
            urllib.request.urlopen(wrong, context=context, timeout=10)
        assert bad.value.code == 401
        # The WebSocket upgrade without the token is refused too.
        port = int(url.rsplit(":", 1)[1].strip("/"))
        with socket.create_connection(("127.0.0.1", port), timeout=10) as raw:
            with context.wrap_socket(raw, server_hostname="127.0.0.1") as tls:
                tls.sendall(b"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\n"
                            b"Connection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
                            b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n" % port)
                assert tls.recv(4096).startswith(b"HTTP/1.1 401")

        with pong_client.Client(gt_server.endpoint) as client:
            world = client.create_world({}, seed=2, tick_rate_hz=30).world_id
            client.reset(world)
            good = urllib.request.Request(url + "api/worlds",
                                          headers={"Authorization": "Bearer " + TOKEN})

            def listed():
                with urllib.request.urlopen(good, context=context, timeout=10) as response:
                    return [w["id"] for w in json.load(response)["worlds"]]

            wait_for(lambda: str(world) in listed(), "the world over HTTPS with the token")

            # The browser: the token once in the address, then the cookie for the rest.
            browser.get(url + "?token=%s&world=%d" % (TOKEN, world))
            frames = wait_for(lambda: browser.execute_script(
                "return window.pongWeb.framesReceived > 5 && window.pongWeb.framesReceived"),
                "frames over WSS")
            assert frames > 5
            assert browser.execute_script("return location.protocol") == "https:"
            browser.save_screenshot(os.path.join(artifacts, "pong-web-tls.png"))
            client.close_world(world)
    finally:
        web.close()
