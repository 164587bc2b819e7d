"""Fixtures for the Python client tests: each test starts the real pong-server on free ports.

The environment (set by tests/python/CMakeLists.txt for ctest) names the binaries:
PONG_SERVER (pong-server), and for the tests that need them PONG_REPLAY (the C++ client's
frame dump), PONG_VIEW (pong-view) and PONG_CONFORMANCE (pong-conformance). PYTHONPATH must
hold <build>/python.
"""

import os
import socket

import pytest

from pong_client.server_process import ServerProcess


def binary(variable):
    """The path in environment variable `variable`; fails the test when it is unset."""
    path = os.environ.get(variable)
    if not path or not os.access(path, os.X_OK):
        pytest.fail("%s must name an executable (got %r); run the tests through ctest"
                    % (variable, path))
    return path


def python_encodings(client):
    """The frame encodings `client`'s server offers, which PongEnv and PongVectorEnv take
    (FRAME_ENCODING_ROW_DELTA among them, through their frame cache)."""
    return list(client.server_info.encodings)


@pytest.fixture
def native():
    """For a test of the compiled library (pong_client/_native.py): skips it in the run with
    PONG_CLIENT_NATIVE=0 (numpy and pong_pb2 only), and fails it when the library did not load
    in any other run, so that no test of it silently runs the fallbacks."""
    from pong_client import _native
    if os.environ.get(_native.ENVIRONMENT) == "0":
        pytest.skip("PONG_CLIENT_NATIVE=0: the compiled library is off")
    assert _native.library is not None, "libpong_client_native.so did not load: %s" % (
        _native.reason)


@pytest.fixture
def server():
    """A pong-server started for this test (lock-step worlds, no ground truth)."""
    with ServerProcess(binary("PONG_SERVER")) as process:
        yield process


@pytest.fixture
def gt_server():
    """A pong-server started with --ground-truth for this test."""
    with ServerProcess(binary("PONG_SERVER"), ["--ground-truth"]) as process:
        yield process


@pytest.fixture
def dead_endpoint():
    """A loopback endpoint nothing listens on (a port just released by the OS)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    return "tcp://127.0.0.1:%d" % port
