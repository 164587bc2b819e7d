"""bootstrap-agent experiment --record-dataset (docs/DATASETS.md, "Recording"): one dataset of
an experiment's units, the experiment's results byte-identical with recording on, no episode
recorded twice by a resumed run, and the shards' datasets merged into the unsharded one; read
back with h5py through pong_client.datasets.
"""

import json
import subprocess

import numpy as np

from pong_client import datasets
from conftest import binary
from test_datasets import check_layout


def experiment(out, *args):
    """bootstrap-agent experiment fig5, 2 trials of 2 episodes (embedded server); recordings
    store packed observations, the cheaper format (the pixels' layout is checked in
    test_datasets.py)."""
    if "--record-dataset" in args:
        args = args + ("--dataset-observations", "packed")
    command = [binary("BOOTSTRAP_AGENT"), "experiment", "fig5", "--trials", "2", "--episodes",
               "2", "--seed", "3", "--out", str(out), "--no-plots", "--no-progress", *args]
    run = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stdout + run.stderr
    return run


def test_an_experiment_records_one_dataset_of_its_units_and_the_same_results(tmp_path):
    """experiment --record-dataset: the results are byte-identical to a run without it; one
    dataset holds every unit's episodes in unit order; a resumed run records none twice; the
    shards' datasets merge into the unsharded one."""
    experiment(tmp_path / "plain")
    experiment(tmp_path / "recorded", "--record-dataset", str(tmp_path / "ds"))
    for name in ("summary.json", "trials.csv"):
        assert (tmp_path / "plain" / name).read_bytes() == \
            (tmp_path / "recorded" / name).read_bytes(), name
    path = tmp_path / "ds" / "pong" / "fig5-v0"
    check_layout(path, packed=True)
    dataset = datasets.Dataset(path)
    units = [e.attrs["unit"] for e in dataset.iterate_episodes()]
    agents = json.loads((tmp_path / "recorded" / "experiment.json").read_text())["agents"]
    arms = len(agents)
    assert units == sorted(units) and set(units) == set(range(2 * arms))
    learning = [(e.attrs["unit"], e.attrs["trial_episode"]) for e in dataset.iterate_episodes()
                if "trial_episode" in e.attrs]
    assert learning == [(u, k) for u in range(2 * arms) for k in (1, 2)]
    for e in dataset.iterate_episodes():  # the random agent perceives nothing
        if "trial_episode" in e.attrs:
            assert ("objects" in e.infos) == (agents[e.attrs["unit"] % arms]["kind"] != "random")
    episodes = dataset.total_episodes
    # A unit a killed run left unfinished runs again and is recorded once.
    (tmp_path / "recorded" / "units" / "trial-000001-agent-00.csv").unlink()
    experiment(tmp_path / "recorded", "--record-dataset", str(tmp_path / "ds"))
    again = datasets.Dataset(path)
    assert again.total_episodes == episodes
    assert [e.attrs["unit"] for e in again.iterate_episodes()] == units
    assert (tmp_path / "plain" / "summary.json").read_bytes() == \
        (tmp_path / "recorded" / "summary.json").read_bytes()
    # Two shards, each with its own root, merge into the unsharded dataset.
    sources = []
    for shard in ("0/2", "1/2"):
        root = tmp_path / ("shard" + shard[0])
        experiment(root / "out", "--shard", shard, "--record-dataset", str(root / "ds"))
        sources.append(str(root / "ds" / "pong" / "fig5-v0"))
    run = subprocess.run([binary("PONG_DATASET"), "merge", "--out", str(tmp_path / "merged"),
                          *sources], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    merged = datasets.Dataset(tmp_path / "merged" / "pong" / "fig5-v0")
    assert merged.total_episodes == episodes
    for a, b in zip(merged.iterate_episodes(), dataset.iterate_episodes()):
        assert a.attrs["unit"] == b.attrs["unit"]
        assert np.array_equal(a.actions, b.actions)
        assert np.array_equal(a.observations, b.observations)
