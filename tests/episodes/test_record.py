"""The episode writer and reader: round trip, numbering, atomicity, bad input, corrupt files."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from smi_console.episodes import EpisodeWriter, read_episode, read_episodes, summaries
from smi_console.errors import (
    ConfigError,
    CorruptFileError,
    InvalidFrameError,
    SchemaVersionError,
    ShapeError,
    StateConflictError,
    StoreError,
    UnknownNameError,
)

from .conftest import JOINTS, OBJECTS, meta, tick, write_episode

REPO = Path(__file__).resolve().parents[2]


def test_an_episode_reads_back_tick_for_tick(tmp_path):
    rng = np.random.default_rng(3)
    ticks = [tick(rng, i) for i in range(60)]
    w = EpisodeWriter(tmp_path / "eps", meta("coffee", seed=3))
    for t in ticks:
        w.add(**t)
    info = {"error_m": 0.002, "grasps": 1, "note": "ok", "ok": True, "failure": None}
    path = w.finish(success=True, info=info)
    assert path == tmp_path / "eps" / "episode_000000"
    assert sorted(p.name for p in path.iterdir()) == ["data.npz", "meta.json"]

    ep = read_episode(path)
    assert ep.n_frames == 60 and ep.summary.frames == 60
    assert ep.summary.duration_s == pytest.approx(0.6)
    assert ep.summary.success and ep.summary.info == info and ep.summary.has_probs
    assert ep.meta == meta("coffee", seed=3)
    assert ep.frames.dtype == np.float32 and ep.frames.shape == (60, 2, 301)
    for key in ("frames", "probs", "commands", "qpos", "qvel", "gripper", "wheels", "objects"):
        want = np.stack([t[key] for t in ticks])
        np.testing.assert_allclose(getattr(ep, key), want, rtol=1e-6, err_msg=key)
    np.testing.assert_array_equal(ep.t, [t["t"] for t in ticks])
    assert ep.steps == tuple(t["step"] for t in ticks)
    assert ep.summary.steps == ("reach", "place")
    assert not ep.frames.flags.writeable  # read-only, like a snapshot's arrays


def test_the_oracle_episode_has_no_probabilities(tmp_path):
    path = write_episode(tmp_path, "box", 20, None, seed=0)
    ep = read_episode(path)
    assert ep.probs is None and not ep.probs_valid.any() and not ep.summary.has_probs
    assert ep.meta.model is None


def test_numbering_continues_after_the_existing_episodes(tmp_path):
    write_episode(tmp_path, "coffee", 5, "m", seed=0)
    (tmp_path / "episode_000007").mkdir()  # a later one, e.g. copied in
    (tmp_path / "episode_000007" / "keep").write_text("x")
    assert write_episode(tmp_path, "box", 5, "m", seed=1).name == "episode_000008"
    assert write_episode(tmp_path, "cart", 5, "m", seed=2).name == "episode_000009"


def test_a_discarded_writer_leaves_nothing(tmp_path):
    rng = np.random.default_rng(0)
    w = EpisodeWriter(tmp_path / "eps", meta())
    for i in range(10):
        w.add(**tick(rng, i))
    w.discard()
    assert not (tmp_path / "eps").exists()  # not even the folder: the writer touched no disk
    with pytest.raises(StateConflictError, match="discarded"):
        w.add(**tick(rng, 10))
    with pytest.raises(StateConflictError):
        w.finish(success=True, info={})


def _child(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


CHILD_HEAD = """
    import os, signal, sys
    from pathlib import Path
    import numpy as np
    from smi_console.episodes import EpisodeWriter
    from tests.episodes.conftest import meta, tick
    root = Path(sys.argv[1] if len(sys.argv) > 1 else {root!r})
    rng = np.random.default_rng(0)
    w = EpisodeWriter(root, meta())
    for i in range(50):
        w.add(**tick(rng, i))
"""


def test_a_writer_killed_mid_episode_leaves_no_episode(tmp_path):
    write_episode(tmp_path, "coffee", 5, "m", seed=0)
    done = _child(
        CHILD_HEAD.format(root=str(tmp_path)) + "    os.kill(os.getpid(), signal.SIGKILL)\n"
    )
    assert done.returncode == -signal.SIGKILL, done.stderr
    assert [e.summary.path.name for e in read_episodes(tmp_path)] == ["episode_000000"]


def test_a_writer_killed_inside_finish_leaves_no_episode_and_its_temp_folder_is_skipped(tmp_path):
    write_episode(tmp_path, "coffee", 5, "m", seed=0)
    kill_at_rename = """
    os.rename = lambda *a: os.kill(os.getpid(), signal.SIGKILL)  # data and meta are written
    w.finish(success=True, info={})
"""
    done = _child(CHILD_HEAD.format(root=str(tmp_path)) + textwrap.indent(kill_at_rename, "    "))
    assert done.returncode == -signal.SIGKILL, done.stderr
    left = [p for p in tmp_path.iterdir() if p.name.startswith(".episode-")]
    assert len(left) == 1 and (left[0] / "data.npz").exists()  # the half-stored episode
    assert [s.path.name for s in summaries(tmp_path)] == ["episode_000000"]
    assert write_episode(tmp_path, "box", 5, "m", seed=1).name == "episode_000001"


def test_a_failing_finish_removes_its_temp_folder_and_can_be_retried(tmp_path, monkeypatch):
    rng = np.random.default_rng(0)
    w = EpisodeWriter(tmp_path, meta())
    w.add(**tick(rng, 0))

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", full_disk)
    with pytest.raises(OSError, match="No space"):
        w.finish(success=True, info={})
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    assert w.finish(success=True, info={}).name == "episode_000000"


BAD_SHAPES = {
    "frames": np.zeros((2, 300)),
    "probs": np.zeros((2, 16)),
    "commands": np.zeros(16),
    "qpos": np.zeros(len(JOINTS) - 1),
    "qvel": np.zeros((len(JOINTS), 1)),
    "gripper": np.zeros(3),
    "wheels": np.zeros(1),
    "objects": np.zeros((len(OBJECTS), 3)),
}


@pytest.mark.parametrize("key", sorted(BAD_SHAPES))
def test_a_tick_of_the_wrong_shape_is_refused_and_nothing_is_recorded(tmp_path, key):
    rng = np.random.default_rng(0)
    w = EpisodeWriter(tmp_path / "eps", meta())
    w.add(**tick(rng, 0))
    with pytest.raises(ShapeError, match=rf"{key} has shape .* expected") as err:
        w.add(**{**tick(rng, 1), key: BAD_SHAPES[key]})
    assert "\n" not in str(err.value)
    assert len(w) == 1 and not (tmp_path / "eps").exists()


@pytest.mark.parametrize("key", ["frames", "probs", "commands", "qpos", "objects"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_tick_with_nan_or_inf_is_refused(tmp_path, key, bad):
    rng = np.random.default_rng(0)
    w = EpisodeWriter(tmp_path, meta())
    t = tick(rng, 0)
    value = np.array(t[key], dtype=np.float64)
    value.flat[3] = bad
    with pytest.raises(InvalidFrameError, match=rf"{key} holds NaN, inf"):
        w.add(**{**t, key: value})
    assert len(w) == 0


def test_time_must_rise_and_steps_need_a_name(tmp_path):
    rng = np.random.default_rng(0)
    w = EpisodeWriter(tmp_path, meta())
    w.add(**tick(rng, 5))
    with pytest.raises(InvalidFrameError, match="rising time"):
        w.add(**tick(rng, 5))
    with pytest.raises(InvalidFrameError, match="finite time"):
        w.add(**{**tick(rng, 6), "t": float("nan")})
    with pytest.raises(ConfigError, match="step must be"):
        w.add(**{**tick(rng, 6), "step": ""})
    assert len(w) == 1


def test_finish_refuses_an_empty_episode_and_bad_info(tmp_path):
    w = EpisodeWriter(tmp_path, meta())
    with pytest.raises(StateConflictError, match="no tick"):
        w.finish(success=True, info={})
    w.add(**tick(np.random.default_rng(0), 0))
    with pytest.raises(ConfigError, match=r"info\['where'\]"):
        w.finish(success=True, info={"where": [1, 2]})
    with pytest.raises(ConfigError, match="not finite"):
        w.finish(success=True, info={"error": float("nan")})
    assert list(tmp_path.iterdir()) == []
    w.finish(success=False, info={})
    with pytest.raises(StateConflictError, match="finished"):
        w.add(**tick(np.random.default_rng(0), 1))


def test_bad_meta_is_refused_listing_what_is_valid():
    with pytest.raises(UnknownNameError, match="elastomer, pla"):
        replace(meta(), support="foam")
    with pytest.raises(ConfigError, match="fps"):
        replace(meta(), fps=0.0)
    with pytest.raises(ConfigError, match="duplicates"):
        replace(meta(), joint_names=("a", "a"))


def _corrupt(path: Path, how: str) -> None:
    if how == "truncated data":
        data = (path / "data.npz").read_bytes()
        (path / "data.npz").write_bytes(data[: len(data) // 2])
    elif how == "no meta":
        (path / "meta.json").unlink()
    elif how == "garbled meta":
        (path / "meta.json").write_text('{"format": "smi-episode", "vers')
    elif how == "wrong frames count":
        d = json.loads((path / "meta.json").read_text())
        (path / "meta.json").write_text(json.dumps({**d, "frames": d["frames"] + 1}))


@pytest.mark.parametrize("how", ["truncated data", "no meta", "garbled meta", "wrong frames count"])
def test_a_corrupt_episode_is_reported_naming_its_folder(tmp_path, how):
    write_episode(tmp_path, "coffee", 10, "m", seed=0)
    path = write_episode(tmp_path, "box", 10, "m", seed=1)
    _corrupt(path, how)
    with pytest.raises(CorruptFileError, match="episode_000001") as err:
        read_episodes(tmp_path)
    assert "\n" not in str(err.value)


def test_an_episode_of_a_newer_format_asks_for_an_update(tmp_path):
    path = write_episode(tmp_path, "coffee", 10, "m", seed=0)
    d = json.loads((path / "meta.json").read_text())
    (path / "meta.json").write_text(json.dumps({**d, "version": 99}))
    with pytest.raises(SchemaVersionError, match="update smi-console"):
        read_episodes(tmp_path)


def test_reading_a_missing_folder_says_so(tmp_path):
    with pytest.raises(StoreError, match="no episodes folder"):
        read_episodes(tmp_path / "nowhere")
    assert os.listdir(tmp_path) == []
