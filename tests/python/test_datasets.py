"""Minari-layout datasets (docs/DATASETS.md): what bootstrap-agent train --record-dataset,
pong-record and pong_client.datasets' recorders write, checked against the dataset standard of
Minari 0.5.3 (docs/content/dataset_standards.md of Farama-Foundation/Minari at v0.5.3; the
minari package itself is not installable here), read back with h5py, replayed on fresh worlds,
merged, and broken on purpose.
"""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

import pong_client
from pong_client import datasets
from conftest import binary

# The standard's metadata.json fields (Minari 0.5.3, "Dataset Metadata") and their JSON types.
METADATA_FIELDS = {
    "dataset_id": str, "total_episodes": int, "total_steps": int, "action_space": str,
    "observation_space": str, "env_spec": str, "code_permalink": str, "author": list,
    "author_email": list, "algorithm_name": str, "minari_version": str, "requirements": list,
}


def record_agent(tmp_path, *args, dataset_id="pong/agent-v0"):
    """bootstrap-agent train (embedded server) with --record-dataset; the dataset's path."""
    command = [binary("BOOTSTRAP_AGENT"), "train", "--record-dataset", str(tmp_path),
               "--dataset-id", dataset_id, *args]
    run = subprocess.run(command, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stderr
    return tmp_path / dataset_id


def replay(dataset_dir, endpoint):
    return subprocess.run([binary("PONG_DATASET"), "replay", str(dataset_dir), "--server",
                           endpoint], capture_output=True, text=True, timeout=240)


@pytest.fixture(scope="module")
def agent_dataset(tmp_path_factory):
    """The full agent's recording: its learning period, then 3 learning episodes, as pixels."""
    return record_agent(tmp_path_factory.mktemp("agent"), "--agent", "full", "--episodes", "3",
                        "--seed", "5")


def info_rows(group, prefix=""):
    """{path: rows} of every dataset under an infos/ group, sub-groups included."""
    rows = {}
    for key, value in group.items():
        if isinstance(value, h5py.Group):
            rows.update(info_rows(value, prefix + key + "/"))
        else:
            rows[prefix + key] = value.shape[0]
    return rows


def check_layout(path, frame_shape=(200, 300), packed=False):
    """Every documented name, type and shape of the standard, field by field."""
    metadata = json.loads((path / "metadata.json").read_text())
    for field, kind in METADATA_FIELDS.items():
        assert isinstance(metadata[field], kind), field
    assert metadata["minari_version"] == datasets.MINARI_VERSION
    assert metadata["data_format"] == "hdf5" and metadata["jpeg_encoding"] is False
    assert str(path).endswith(metadata["dataset_id"])
    observation_space = json.loads(metadata["observation_space"])
    n = frame_shape[0] * frame_shape[1]
    shape = [(n + 7) // 8] if packed else list(frame_shape)
    assert observation_space["type"] == "Box" and observation_space["dtype"] == "uint8"
    assert observation_space["shape"] == shape
    assert np.array(observation_space["low"]).shape == tuple(shape)
    assert np.array(observation_space["high"]).max() == (255 if packed else 1)
    assert json.loads(metadata["action_space"]) == {"type": "Discrete", "dtype": "int64",
                                                    "start": 0, "n": 3}
    assert json.loads(metadata["env_spec"])["entry_point"] == "pong_client.env:PongEnv"
    total_steps = 0
    with h5py.File(path / "data" / "main_data.hdf5", "r") as f:
        names = sorted(f.keys(), key=lambda name: int(name.split("_")[1]))
        assert names == ["episode_%d" % i for i in range(metadata["total_episodes"])]
        for i, name in enumerate(names):
            group = f[name]
            steps = int(group.attrs["total_steps"])
            assert group.attrs["id"] == i and group.attrs["id"].dtype == np.int64
            assert group.attrs["total_steps"].dtype == np.int64
            observations = group["observations"]
            assert observations.dtype == np.uint8
            assert observations.shape == (steps + 1,) + tuple(shape)
            assert observations.compression == "gzip" and observations.chunks is not None
            assert observations.maxshape[0] is None
            assert group["actions"].dtype == np.int64 and group["actions"].shape == (steps,)
            assert group["rewards"].dtype == np.float64 and group["rewards"].shape == (steps,)
            for flag in ("terminations", "truncations"):
                assert group[flag].dtype == np.bool_ and group[flag].shape == (steps,)
            assert group["terminations"][-1] or group["truncations"][-1]
            for key, rows in info_rows(group["infos"]).items():
                assert rows in (steps + 1, steps), key
            if steps:
                assert group.attrs["rewards_sum"] == pytest.approx(group["rewards"][()].sum())
            if not packed:
                assert set(np.unique(observations[()])) <= {0, 1}
            total_steps += steps
    assert metadata["total_steps"] == total_steps


def test_the_agent_recording_has_the_standard_layout(agent_dataset):
    check_layout(agent_dataset)


def test_packed_observations_are_the_wire_bits_and_described_so(tmp_path):
    path = record_agent(tmp_path, "--agent", "random", "--episodes", "1",
                        "--dataset-observations", "packed")
    check_layout(path, packed=True)
    dataset = datasets.Dataset(path)
    assert dataset.observation_space.shape == (7500,)


def test_the_python_reader_gives_minaris_episode_fields(agent_dataset):
    dataset = datasets.Dataset(agent_dataset)
    assert dataset.total_episodes == len(dataset.episode_indices) > 3  # learning period too
    learning = []
    for episode in dataset.iterate_episodes():
        assert episode.observations.shape == (len(episode) + 1, 200, 300)
        assert episode.actions.shape == episode.rewards.shape == (len(episode),)
        assert episode.infos["world_step"][0] == 0
        assert list(episode.infos["world_step"][1:]) == list(range(1, len(episode) + 1))
        if "trial_episode" in episode.attrs:
            learning.append(episode.attrs["trial_episode"])
    assert learning == [1, 2, 3]
    assert dataset.observation_space.contains(dataset[0].observations[0])


def test_the_agent_records_what_it_perceived_per_frame(agent_dataset):
    """infos/objects/... and infos/qualitative (docs/DATASETS.md "Infos"), read with h5py: one
    row per frame, one column per learned object and per variable in use."""
    perceived = 0
    with h5py.File(agent_dataset / "data" / "main_data.hdf5", "r") as f:
        for name in f:
            group = f[name]
            infos = group["infos"]
            steps = int(group.attrs["total_steps"])
            if "objects" not in infos:
                assert "trial_episode" not in group.attrs  # the learning period's babbling
                continue
            perceived += 1
            objects = group.attrs["objects"].split(";")
            assert objects == ["l", "r", "p"]
            tracked, box, centroid = (infos["objects"][k] for k in ("tracked", "box",
                                                                     "centroid"))
            assert tracked.dtype == np.bool_ and tracked.shape == (steps + 1, 3)
            assert box.dtype == np.int32 and box.shape == (steps + 1, 3, 4)
            assert centroid.dtype == np.float64 and centroid.shape == (steps + 1, 3, 2)
            tracked, box, centroid = tracked[()], box[()], centroid[()]
            assert (box[~tracked] == -1).all() and np.isnan(centroid[~tracked]).all()
            assert tracked[:, 2].mean() > 0.9  # the puck is tracked on nearly every frame
            inside = tracked
            assert (box[inside][:, 0] <= box[inside][:, 2]).all()
            assert (box[inside][:, 1] <= box[inside][:, 3]).all()
            # The centroid lies in its box.
            for axis, (low, high) in ((0, (0, 2)), (1, (1, 3))):
                c = centroid[inside][:, axis]
                assert (box[inside][:, low] <= c + 1e-9).all()
                assert (c <= box[inside][:, high] + 1e-9).all()
            variables = group.attrs["qualitative_variables"].split(";")
            assert variables == group.attrs["variables"].split(";")
            qualitative = infos["qualitative"]
            assert qualitative.dtype == np.int8
            assert qualitative.shape == (steps + 1, len(variables))
            values = set(np.unique(qualitative[()]))
            assert values <= {-128, -1, 0, 1} and values & {-1, 1}
    assert perceived == 3
    episode = next(e for e in datasets.Dataset(agent_dataset).iterate_episodes()
                   if "objects" in e.infos)
    assert set(episode.infos["objects"]) == {"tracked", "box", "centroid"}
    assert episode.infos["objects"]["box"].shape == (len(episode) + 1, 3, 4)


def copy_dataset(source, tmp_path, dataset_id):
    copy = tmp_path / dataset_id
    copy.mkdir(parents=True)
    subprocess.run(["cp", "-r", str(source / "data"), str(source / "metadata.json"), str(copy)],
                   check=True)
    return copy


def add_truth(dataset_dir, endpoint):
    return subprocess.run([binary("PONG_DATASET"), "add-truth", str(dataset_dir), "--server",
                           endpoint], capture_output=True, text=True, timeout=240)


def test_add_truth_puts_the_servers_ground_truth_beside_what_the_agent_tracked(
        agent_dataset, gt_server, server, tmp_path):
    """pong-dataset add-truth replays the agent's episodes on a --ground-truth server: every
    episode gains infos/truth/<object>/{box,velocity}, and the true puck box is the box the
    agent tracked (within 1 px, the rendering's rounding, on 95% of the frames it tracked)."""
    path = copy_dataset(agent_dataset, tmp_path, "pong/truth-v0")
    run = add_truth(path, gt_server.endpoint)
    assert run.returncode == 0, run.stdout + run.stderr
    total = json.loads((path / "metadata.json").read_text())["total_episodes"]
    assert "ground truth added to %d episodes" % total in run.stdout
    compared = close = 0
    with h5py.File(path / "data" / "main_data.hdf5", "r") as f:
        for name in f:
            infos = f[name]["infos"]
            steps = int(f[name].attrs["total_steps"])
            assert set(infos["truth"]) == {"left_paddle", "right_paddle", "puck"}
            for obj in infos["truth"].values():
                assert obj["box"].dtype == np.float64 and obj["box"].shape == (steps + 1, 4)
                assert obj["velocity"].dtype == np.float64
                assert obj["velocity"].shape == (steps + 1, 2)
            if "objects" not in infos:
                continue
            puck = f[name].attrs["objects"].split(";").index("p")
            tracked = infos["objects"]["tracked"][:, puck]
            seen = infos["objects"]["box"][:, puck][tracked]
            true = infos["truth"]["puck"]["box"][()][tracked]
            compared += len(seen)
            close += int((np.abs(seen - true) <= 1.0).all(axis=1).sum())
            paddle = infos["truth"]["left_paddle"]["velocity"][()]
            assert (paddle[:, 0] == 0).all()  # paddles move in y only
    assert compared > 100 and close >= 0.95 * compared
    # The episodes still replay; a server without ground truth is refused by name.
    assert replay(path, server.endpoint).returncode == 0
    refused = add_truth(path, server.endpoint)
    assert refused.returncode == 1 and "--ground-truth" in refused.stderr
    episode = datasets.Dataset(path)[0]
    assert episode.infos["truth"]["puck"]["box"].shape == (len(episode) + 1, 4)


def test_recorded_agent_episodes_replay_to_the_recorded_frames(agent_dataset, server):
    run = replay(agent_dataset, server.endpoint)
    assert run.returncode == 0, run.stdout + run.stderr
    assert " 0 differ, 0 not replayable" in run.stdout


def test_replay_finds_a_changed_action(agent_dataset, server, tmp_path):
    copy = tmp_path / "pong" / "changed-v0"
    copy.mkdir(parents=True)
    subprocess.run(["cp", "-r", str(agent_dataset / "data"), str(agent_dataset / "metadata.json"),
                    str(copy)], check=True)
    with h5py.File(copy / "data" / "main_data.hdf5", "r+") as f:
        actions = f["episode_0"]["actions"]
        actions[2] = (actions[2] + 1) % 3
    run = replay(copy, server.endpoint)
    assert run.returncode == 1
    assert "step 3: the frame differs" in run.stdout


def test_the_python_recorder_writes_what_replays(server, tmp_path):
    env = pong_client.PongEnv(server.endpoint, seed=11, config={"max_steps": 80,
                                                               "pixel_noise": 0.02})
    rng = np.random.default_rng(0)
    with datasets.RecordEpisodes(env, tmp_path, "pong/py-v0") as recorder:
        for episode in range(3):
            recorder.reset(seed=100 if episode == 1 else None)
            done = False
            while not done:
                _, _, terminated, truncated, _ = recorder.step(int(rng.integers(3)))
                done = terminated or truncated
        recorder.reset()
        recorder.step(0)  # an episode cut short at close()
    path = tmp_path / "pong" / "py-v0"
    check_layout(path)
    dataset = datasets.Dataset(path)
    assert dataset.total_episodes == 4
    assert [e.seed for e in dataset.iterate_episodes()] == [None, 100, None, None]
    assert dataset[3].attrs["cut_short"] == 1 and dataset[3].truncations[-1]
    run = replay(path, server.endpoint)
    assert run.returncode == 0, run.stdout + run.stderr


def test_the_vector_recorder_writes_every_sub_environments_episodes(server, tmp_path):
    env = pong_client.PongVectorEnv(3, server.endpoint, seed=21, config={"max_steps": 40},
                                    obs_type="packed")
    with datasets.RecordVectorEpisodes(env, tmp_path, "pong/vec-v0") as recorder:
        recorder.reset()
        for _ in range(100):
            recorder.step(np.array([0, 1, 2]))
    path = tmp_path / "pong" / "vec-v0"
    check_layout(path)
    dataset = datasets.Dataset(path)
    ended = [e for e in dataset.iterate_episodes() if not e.attrs["cut_short"]]
    assert len(ended) >= 6
    assert {e.attrs["world_key"] for e in ended} == {"python-world-%d" % w
                                                     for w in env.world_ids}
    run = replay(path, server.endpoint)
    assert run.returncode == 0, run.stdout + run.stderr


def test_pong_record_records_a_world_from_the_stream(server, tmp_path):
    client = pong_client.Client(server.endpoint)
    spec = client.create_world(config={"max_steps": 50}, seed=31)
    record = subprocess.Popen(
        [binary("PONG_RECORD"), "--stream", server.stream_endpoint, "--world",
         str(spec.world_id), "--record-dataset", str(tmp_path), "--episodes", "2",
         "--world-seed", "31", "--world-config", '{"max_steps": 50}', "--idle-timeout", "20"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)  # the subscription reaches the server
    actions = []
    for _ in range(2):
        obs = client.reset(spec.world_id)
        while not (obs.terminated or obs.truncated):
            action = len(actions) % 3
            actions.append(action)
            obs = client.step(spec.world_id, pong_client.WIRE_ACTIONS[action])
    out, err = record.communicate(timeout=60)
    assert record.returncode == 0, err
    path = tmp_path / "pong" / "stream-v0"
    check_layout(path)
    dataset = datasets.Dataset(path)
    assert list(np.concatenate([e.actions for e in dataset.iterate_episodes()])) == actions
    run = replay(path, server.endpoint)
    assert run.returncode == 0, run.stdout + run.stderr


def test_pong_record_logs_one_json_object_per_line(server, tmp_path):
    client = pong_client.Client(server.endpoint)
    spec = client.create_world(config={"max_steps": 20}, seed=32)
    record = subprocess.Popen(
        [binary("PONG_RECORD"), "--stream", server.stream_endpoint, "--world",
         str(spec.world_id), "--record-dataset", str(tmp_path), "--episodes", "1",
         "--idle-timeout", "20", "--log-format", "json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(1.0)  # the subscription reaches the server
    obs = client.reset(spec.world_id)
    while not (obs.terminated or obs.truncated):
        obs = client.step(spec.world_id, pong_client.WIRE_ACTIONS[2])
    out, err = record.communicate(timeout=60)
    assert record.returncode == 0, err
    records = [json.loads(line) for line in out.splitlines()]
    assert [r["level"] for r in records] == ["info", "info"], out
    assert records[0]["message"].endswith("steps recorded"), out
    assert records[1]["message"].endswith("1 episodes, %d steps" % obs.step)
    # An error is a JSON record too, and names what was wrong.
    idle = subprocess.run(
        [binary("PONG_RECORD"), "--stream", server.stream_endpoint, "--world",
         str(spec.world_id), "--record-dataset", str(tmp_path / "idle"), "--idle-timeout",
         "0.5", "--log-format", "json"], capture_output=True, text=True, timeout=30)
    assert idle.returncode == 1
    (error,) = [json.loads(line) for line in idle.stdout.splitlines()]
    assert error["level"] == "error"
    assert "no frame of world %d" % spec.world_id in error["message"]


def test_shards_merge_into_one_dataset(server, tmp_path):
    sources = []
    for shard in range(2):
        env = pong_client.PongEnv(server.endpoint, seed=40 + shard, config={"max_steps": 30})
        with datasets.RecordEpisodes(env, tmp_path / ("shard%d" % shard), "pong/s-v0") as r:
            for _ in range(2):
                r.reset()
                while not any(r.step(2)[2:4]):
                    pass
        sources.append(str(tmp_path / ("shard%d" % shard) / "pong" / "s-v0"))
    run = subprocess.run([binary("PONG_DATASET"), "merge", "--out", str(tmp_path / "merged"),
                          "--dataset-id", "pong/merged-v0", *sources],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    path = tmp_path / "merged" / "pong" / "merged-v0"
    check_layout(path)
    merged = datasets.Dataset(path)
    assert merged.total_episodes == 4
    parts = [datasets.Dataset(s) for s in sources]
    expected = [e.observations for p in parts for e in p.iterate_episodes()]
    for episode, observations in zip(merged.iterate_episodes(), expected):
        assert np.array_equal(episode.observations, observations)
    assert replay(path, server.endpoint).returncode == 0


def test_a_corrupt_episode_is_named_by_both_readers(agent_dataset, tmp_path):
    copy = tmp_path / "pong" / "corrupt-v0"
    copy.mkdir(parents=True)
    subprocess.run(["cp", "-r", str(agent_dataset / "data"), str(agent_dataset / "metadata.json"),
                    str(copy)], check=True)
    main = copy / "data" / "main_data.hdf5"
    with h5py.File(main, "r") as f:
        chunk = f["episode_1"]["observations"].id.get_chunk_info(0)
    with open(main, "r+b") as f:
        f.seek(chunk.byte_offset)
        f.write(b"\x5a" * chunk.size)
    with pytest.raises(datasets.DatasetError, match="%s: episode_1" % main):
        list(datasets.Dataset(copy).iterate_episodes())
    run = subprocess.run([binary("PONG_DATASET"), "info", str(copy)], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 1
    assert "%s: episode_1" % main in run.stderr


def test_a_truncated_file_is_a_clear_error_never_a_crash(agent_dataset, tmp_path):
    copy = tmp_path / "pong" / "truncated-v0"
    copy.mkdir(parents=True)
    subprocess.run(["cp", "-r", str(agent_dataset / "data"), str(agent_dataset / "metadata.json"),
                    str(copy)], check=True)
    main = copy / "data" / "main_data.hdf5"
    os.truncate(main, main.stat().st_size // 2)
    with pytest.raises(datasets.DatasetError, match=str(main)):
        list(datasets.Dataset(copy).iterate_episodes())
    run = subprocess.run([binary("PONG_DATASET"), "info", str(copy)], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 1 and str(main) in run.stderr


def test_a_recording_killed_mid_episode_keeps_its_finished_episodes(server, tmp_path):
    script = textwrap.dedent("""
        import sys, pong_client
        from pong_client import datasets
        env = pong_client.PongEnv(sys.argv[1], seed=3, config={"max_steps": 40})
        recorder = datasets.RecordEpisodes(env, sys.argv[2], "pong/killed-v0")
        for episode in range(3):
            recorder.reset()
            for step in range(40):
                recorder.step(2)
                if episode == 2 and step == 10:
                    print("mid-episode", flush=True)
                    sys.stdin.readline()
    """)
    child = subprocess.Popen([sys.executable, "-c", script, server.endpoint, str(tmp_path)],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                             env=os.environ)
    assert child.stdout.readline().strip() == "mid-episode"
    child.send_signal(signal.SIGKILL)
    child.wait(timeout=30)
    dataset = datasets.Dataset(tmp_path / "pong" / "killed-v0")
    assert dataset.total_episodes == 2
    assert [len(e) for e in dataset.iterate_episodes()] == [40, 40]
