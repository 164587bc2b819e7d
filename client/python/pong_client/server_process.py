"""Starts a real pong-server binary on free loopback ports (for tests, benchmarks, demos).

The server binds tcp://127.0.0.1:* for its request and stream sockets and reports the ports
it got in the --ready-file JSON ({"endpoint": ..., "stream_endpoint": ...}); start waits for
that file. stop() sends SIGTERM and waits (SIGKILL after 5 s).
"""

import json
import os
import subprocess
import tempfile
import time

from .errors import PongError


class ServerProcess:
    """A running pong-server child process; use as a context manager.

    Args:
        binary: path of the pong-server executable.
        extra_args: appended to the command line, e.g. ["--ground-truth"].
        start_timeout_s: how long to wait for the ready file.
    """

    def __init__(self, binary, extra_args=(), start_timeout_s=10.0):
        self._dir = tempfile.TemporaryDirectory(prefix="pong-server-")
        ready = os.path.join(self._dir.name, "ready.json")
        self.log_path = os.path.join(self._dir.name, "server.log")
        self._log = open(self.log_path, "wb")
        command = [binary, "--bind", "tcp://127.0.0.1:*", "--stream", "tcp://127.0.0.1:*",
                   "--ready-file", ready, *extra_args]
        self.process = subprocess.Popen(command, stdout=self._log, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + start_timeout_s
        info = None
        while info is None:
            if self.process.poll() is not None:
                self.stop()
                raise PongError("pong-server exited with %d before it was ready: %s"
                                % (self.process.returncode, " ".join(command)))
            if time.monotonic() > deadline:
                self.stop()
                raise PongError("pong-server wrote no ready file within %.0f s" %
                                start_timeout_s)
            try:
                with open(ready) as f:
                    info = json.load(f)
            except (OSError, ValueError):  # not written yet, or being written
                time.sleep(0.02)
        self.endpoint = info["endpoint"]
        self.stream_endpoint = info["stream_endpoint"]
        self.metrics_url = info.get("metrics")  # with --metrics

    def log(self):
        """The server's output so far."""
        self._log.flush()
        with open(self.log_path, "rb") as f:
            return f.read().decode(errors="replace")

    def alive(self):
        return self.process.poll() is None

    def stop(self):
        """Terminates the server and waits for it. Idempotent."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if not self._log.closed:
            self._log.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        self._dir.cleanup()
