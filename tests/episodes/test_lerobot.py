"""The LeRobot v3 export: the layout as written (pyarrow), then LeRobot's own loader."""

from __future__ import annotations

import json

import numpy as np
import pytest

from smi_console.episodes import read_episodes
from smi_console.episodes.lerobot import export_lerobot
from smi_console.errors import ConfigError

from .conftest import EPISODES, JOINTS, OBJECTS, write_episode
from .lerobot_env import IN_CI

if IN_CI:  # CI installs the dev tools: a missing pyarrow fails there
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq
else:
    pd = pytest.importorskip("pandas")
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")

LENGTHS = [n for _, n, _ in EPISODES]


def source_columns(episodes, stride=1):
    """What the export's columns must hold, from the episodes as read back."""
    eps = read_episodes(episodes)
    sel = slice(None, None, stride)
    return {
        "observation.skin": np.concatenate([e.frames[sel].reshape(-1, 602) for e in eps]),
        "action": np.concatenate([e.commands[sel].reshape(-1, 16) for e in eps]),
        "observation.state": np.concatenate(
            [np.hstack([e.qpos[sel], e.gripper[sel], e.wheels[sel]]) for e in eps]
        ),
        "observation.probs": np.concatenate([e.probs[sel].reshape(-1, 34) for e in eps]),
        "observation.objects": np.concatenate([e.objects[sel].reshape(-1, 14) for e in eps]),
        "observation.velocity": np.concatenate([e.qvel[sel] for e in eps]),
    }


def test_the_export_writes_lerobots_v3_layout(episodes, tmp_path):
    out = tmp_path / "lerobot"
    report = export_lerobot(episodes, out)
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert files == [
        "README.md",
        "data/chunk-000/file-000.parquet",
        "meta/episodes/chunk-000/file-000.parquet",
        "meta/info.json",
        "meta/stats.json",
        "meta/tasks.parquet",
    ]
    assert report.frames == sum(LENGTHS) and report.episodes == 3 and report.notes == ()
    info = json.loads((out / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["fps"] == 100
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (3, 440, 3)
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["video_path"] is None and info["splits"] == {"train": "0:3"}
    shapes = {k: f["shape"] for k, f in info["features"].items()}
    assert shapes == {
        "observation.state": [len(JOINTS) + 4],
        "observation.velocity": [len(JOINTS)],
        "observation.skin": [602],
        "observation.probs": [34],
        "observation.objects": [7 * len(OBJECTS)],
        "action": [16],
        "timestamp": [1],
        "frame_index": [1],
        "episode_index": [1],
        "index": [1],
        "task_index": [1],
    }
    assert info["features"]["action"]["names"][:2] == ["left.vx", "left.vy"]
    assert info["features"]["observation.skin"]["names"][:2] == ["left.c00.f1", "left.c00.f2"]

    data = pq.read_table(out / "data/chunk-000/file-000.parquet")
    skin_type = data.schema.field("observation.skin").type
    assert isinstance(skin_type, pa.FixedSizeListType) and skin_type.list_size == 602
    assert skin_type.value_type == pa.float32()
    assert data.schema.field("timestamp").type == pa.float32()
    assert data.schema.field("index").type == pa.int64()
    df = data.to_pandas()
    np.testing.assert_array_equal(df["index"], np.arange(440))
    np.testing.assert_array_equal(df["episode_index"], np.repeat([0, 1, 2], LENGTHS))
    frame = np.concatenate([np.arange(n) for n in LENGTHS])
    np.testing.assert_array_equal(df["frame_index"], frame)
    np.testing.assert_allclose(df["timestamp"], frame / 100, atol=1e-6)
    np.testing.assert_array_equal(df["task_index"], np.repeat([0, 1, 2], LENGTHS))
    for key, want in source_columns(episodes).items():
        np.testing.assert_allclose(np.stack(df[key]), want, rtol=1e-6, err_msg=key)

    eps = pd.read_parquet(out / "meta/episodes/chunk-000/file-000.parquet")
    assert eps["dataset_from_index"].tolist() == [0, 150, 240]
    assert eps["dataset_to_index"].tolist() == [150, 240, 440]
    assert eps["length"].tolist() == LENGTHS
    assert [list(t) for t in eps["tasks"]] == [["make coffee"], ["move box"], ["push cart"]]
    assert eps["source"].tolist() == ["episode_000000", "episode_000001", "episode_000002"]
    assert eps["success"].tolist() == [True, True, False]
    tasks = pd.read_parquet(out / "meta/tasks.parquet")
    assert tasks.index.tolist() == ["make coffee", "move box", "push cart"]
    assert tasks["task_index"].tolist() == [0, 1, 2]

    stats = json.loads((out / "meta/stats.json").read_text())
    skin = source_columns(episodes)["observation.skin"]
    np.testing.assert_allclose(stats["observation.skin"]["mean"], skin.mean(0), rtol=1e-5)
    np.testing.assert_allclose(stats["observation.skin"]["std"], skin.std(0), rtol=1e-4)
    np.testing.assert_allclose(stats["observation.skin"]["max"], skin.max(0))
    assert stats["observation.skin"]["count"] == [440] and stats["index"]["max"] == [439]
    keys = {"min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99"}
    assert set(stats["action"]) == keys
    first = np.asarray(eps["stats/observation.skin/q50"][0])
    np.testing.assert_allclose(first, np.median(skin[:150], axis=0), rtol=1e-5)


def test_a_lower_fps_keeps_every_nth_tick(episodes, tmp_path):
    report = export_lerobot(episodes, tmp_path / "out", fps=20)
    assert (report.fps, report.stride) == (20, 5)
    df = pq.read_table(tmp_path / "out/data/chunk-000/file-000.parquet").to_pandas()
    lengths = [len(range(0, n, 5)) for n in LENGTHS]
    assert len(df) == sum(lengths) == report.frames
    np.testing.assert_allclose(
        df["timestamp"], np.concatenate([np.arange(n) * 0.05 for n in lengths]), atol=1e-6
    )
    for key, want in source_columns(episodes, stride=5).items():
        np.testing.assert_allclose(np.stack(df[key]), want, rtol=1e-6, err_msg=key)
    with pytest.raises(ConfigError, match=r"valid: 1, 2, 4, 5, 10, 20, 25, 50, 100"):
        export_lerobot(episodes, tmp_path / "out2", fps=30)
    assert not (tmp_path / "out2").exists()


def test_probabilities_are_left_out_when_some_episodes_are_the_oracles(tmp_path):
    root = tmp_path / "eps"
    write_episode(root, "coffee", 30, "default", seed=0)
    write_episode(root, "coffee", 20, None, seed=1)
    report = export_lerobot(root, tmp_path / "auto")
    assert "observation.probs" not in report.features
    assert "episode_000001" in report.notes[0]
    report = export_lerobot(root, tmp_path / "zeros", probs=True)
    df = pq.read_table(tmp_path / "zeros/data/chunk-000/file-000.parquet").to_pandas()
    assert np.stack(df["observation.probs"])[30:].max() == 0.0
    assert np.stack(df["observation.probs"])[:30].sum(1) == pytest.approx(2.0, abs=1e-5)


def test_episodes_of_different_robots_are_not_mixed(tmp_path):
    from dataclasses import replace

    from smi_console.episodes import EpisodeWriter

    from .conftest import meta, tick

    root = tmp_path / "eps"
    write_episode(root, "coffee", 10, "m", seed=0)
    w = EpisodeWriter(root, replace(meta(), object_names=("cup",)))
    rng = np.random.default_rng(0)
    for i in range(5):
        w.add(**{**tick(rng, i), "objects": np.zeros((1, 7))})
    w.finish(success=True, info={})
    with pytest.raises(ConfigError, match="episode_000001 has other object_names"):
        export_lerobot(root, tmp_path / "out")


def test_without_pyarrow_the_export_says_what_to_install(episodes, tmp_path, monkeypatch):
    import sys

    from smi_console.errors import SmiError

    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow now fails
    with pytest.raises(SmiError, match="pip install pyarrow pandas"):
        export_lerobot(episodes, tmp_path / "out")
    assert not (tmp_path / "out").exists()
