"""Experiments in the browser: pong-web --experiment follows a running bootstrap-agent
experiment through its output directory, in headless Chromium. The curves gain points while
the experiment runs, and what the page downloads equals what the directory holds: the rows CSV
is trials.csv byte for byte, the curves CSV is summary.json's per-episode means and 95%
intervals."""

import csv
import io
import json
import os
import subprocess
import time

from conftest import WebProcess, binary, wait_for

# The page's latest answer for the experiment, and the rows it held at each refresh.
READ_EXPERIMENT = """
const e = window.pongWeb.experiments[0];
if (!e) return null;
const canvas = document.querySelector('#experiments canvas.curves');
const pixels = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
let drawn = 0;
for (let i = 3; i < pixels.length; i += 4) if (pixels[i] > 0) ++drawn;
return {experiment: e, rows_seen: window.pongWeb.experimentRows[0],
        progress: document.querySelector('#experiments .progress').textContent, drawn};
"""

# The download behind a link of the page, fetched by the page itself.
FETCH_LINK = """
const done = arguments[arguments.length - 1];
fetch(document.querySelector(arguments[0]).href).then((r) => r.text()).then(done);
"""


def test_a_running_experiments_curves_gain_points_and_download_as_the_directory_holds(
        gt_server, browser, artifacts, tmp_path):
    out = tmp_path / "fig5"
    web = WebProcess(gt_server, ["--experiment", str(out)])
    experiment = None
    try:
        browser.get(web.url)
        waiting = wait_for(lambda: browser.execute_script(READ_EXPERIMENT),
                           "the experiment's panel")
        assert "waiting for the experiment to start" in waiting["progress"]
        # One unit at a time, so that units finish one by one while the page watches.
        experiment = subprocess.Popen(
            [binary("BOOTSTRAP_AGENT"), "experiment", "fig5", "--trials", "40", "--episodes",
             "20", "--jobs", "1", "--batch", "1", "--no-plots", "--no-progress", "--out",
             str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        seen_while_running = set()
        while experiment.poll() is None:
            state = browser.execute_script(READ_EXPERIMENT)
            if experiment.poll() is None and state["experiment"]["arms"]:
                seen_while_running.add(state["experiment"]["rows"])
            time.sleep(0.1)
        assert experiment.returncode == 0, experiment.stderr.read()
        state = wait_for(lambda: (lambda s: s if s["experiment"]["finished"] else None)(
            browser.execute_script(READ_EXPERIMENT)), "the finished experiment in the page")
        browser.save_screenshot(os.path.join(artifacts, "pong-web-experiment.png"))
        rows_csv = browser.execute_async_script(FETCH_LINK, "#experiments a.rows-csv")
        curves_csv = browser.execute_async_script(FETCH_LINK, "#experiments a.curves-csv")
    finally:
        if experiment is not None and experiment.poll() is None:
            experiment.kill()
            experiment.wait()
        web.close()

    total_rows = 40 * 20 * 4
    partial = sorted(r for r in seen_while_running if 0 < r < total_rows)
    assert len(partial) >= 2, (
        "the page showed the curves growing while the experiment ran: %s" % sorted(
            seen_while_running))
    rows_seen = state["rows_seen"]
    assert rows_seen == sorted(rows_seen) and rows_seen[-1] == total_rows, rows_seen
    assert state["experiment"]["trials_done"] == 40
    assert "finished" in state["progress"]
    assert state["drawn"] > 1000, "the curves and their bands are drawn"

    assert rows_csv.encode() == (out / "trials.csv").read_bytes()
    summary = json.loads((out / "summary.json").read_text())
    curves = list(csv.DictReader(io.StringIO(curves_csv)))
    assert len(curves) == 4 * 20
    for row in curves:
        arm = summary["agents"][row["agent"]]
        e = int(row["episode"]) - 1
        assert int(row["trials"]) == arm["trials"] == 40
        for field, key in (("mean_hits", "mean_hits"), ("ci95_low", "ci95_low"),
                           ("ci95_high", "ci95_high")):
            assert abs(float(row[field]) - arm[key][e]) <= 1e-9 * max(1, abs(arm[key][e])), (
                row, field, arm[key][e])
    page_curves = state["experiment"]["curves"]
    assert [len(c) for c in page_curves] == [20] * 4, "every episode's point is kept"
