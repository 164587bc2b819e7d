"""Fixtures of the pong-web tests: the real pong-server, the real pong-web gateway before it,
and a real headless Chromium driven by Selenium (Debian's chromium, chromium-driver and
python3-selenium).

The environment (tests/web/CMakeLists.txt) names PONG_SERVER and PONG_WEB, and PONG_WEB_ARTIFACTS,
the folder where screenshots are kept. PYTHONPATH holds <build>/python.
"""

import os
import re
import shutil
import subprocess
import time

import pytest

from pong_client.server_process import ServerProcess

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"


def binary(variable):
    """The path in environment variable `variable`; fails the test when it is unset."""
    path = os.environ.get(variable)
    if not path or not os.access(path, os.X_OK):
        pytest.fail("%s must name an executable (got %r); run the tests through ctest"
                    % (variable, path))
    return path


class WebProcess:
    """pong-web on a free port of `listen` before `server`; `url` is its page, `startup` what
    it printed until it served."""

    def __init__(self, server, extra_args=(), listen="127.0.0.1:0"):
        self.process = subprocess.Popen(
            [binary("PONG_WEB"), "--server", server.endpoint, "--stream", server.stream_endpoint,
             "--listen", listen, *extra_args],
            stderr=subprocess.PIPE, text=True)
        self.startup = ""
        match = None
        while match is None:
            line = self.process.stderr.readline()
            assert line, "pong-web did not start: %r" % self.startup
            self.startup += line
            match = re.search(r"serving (https?://\S+/)", line)
        self.url = match.group(1)

    def close(self):
        self.process.terminate()
        try:
            assert self.process.wait(timeout=10) == 0, "pong-web did not stop cleanly"
        finally:
            if self.process.poll() is None:
                self.process.kill()


@pytest.fixture
def gt_server():
    """A pong-server started with --ground-truth for this test."""
    with ServerProcess(binary("PONG_SERVER"), ["--ground-truth"]) as process:
        yield process


@pytest.fixture
def web(gt_server):
    gateway = WebProcess(gt_server)
    yield gateway
    gateway.close()


@pytest.fixture
def artifacts():
    """The folder where the tests keep screenshots (created)."""
    folder = os.environ.get("PONG_WEB_ARTIFACTS")
    if not folder:
        pytest.fail("PONG_WEB_ARTIFACTS must name a folder; run the tests through ctest")
    os.makedirs(folder, exist_ok=True)
    return folder


@pytest.fixture
def browser(tmp_path):
    """Headless Chromium through chromedriver, with a fresh profile."""
    for path in (CHROMIUM, CHROMEDRIVER):
        if not os.access(path, os.X_OK):
            pytest.fail("%s is missing: scripts/install-deps.sh installs chromium and "
                        "chromium-driver" % path)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--ignore-certificate-errors",
                 "--disable-component-update", "--disable-sync",
                 "--window-size=1100,900", "--user-data-dir=%s" % (tmp_path / "profile")):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.set_script_timeout(30)
    yield driver
    driver.quit()
    shutil.rmtree(tmp_path / "profile", ignore_errors=True)


def wait_for(predicate, what, timeout_s=30, interval_s=0.05):
    """Polls `predicate` until it returns something true; fails naming `what` after timeout_s."""
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        assert time.monotonic() < deadline, "timed out waiting for " + what
        time.sleep(interval_s)
