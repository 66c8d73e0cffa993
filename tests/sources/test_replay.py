import numpy as np
import pytest

from smi_console.data.meta import TrajectoryMeta
from smi_console.data.store import Store
from smi_console.errors import SourceError
from smi_console.sources.replay import ReplaySource, open_replay, store_lanes
from smi_console.sources.spec import SourceSpec, open_source, parse_source


def _store(path, sides=("left", "right", "left")):
    rng = np.random.default_rng(0)
    signals = []
    with Store.create(path) as store:
        for side in sides:
            x = rng.random((375, 301)).astype(np.float32)
            store.append(x, TrajectoryMeta(label="push", side=side))
            signals.append((side, x))
    return signals


def test_a_store_plays_each_patch_s_own_trajectories_in_id_order(tmp_path) -> None:
    signals = _store(tmp_path / "s")
    lanes = store_lanes(tmp_path / "s")
    assert lanes.shape == (750, 2, 301)
    left = [x for s, x in signals if s == "left"]
    assert np.array_equal(lanes[:, 0], np.concatenate(left))
    right = signals[1][1]
    assert np.array_equal(lanes[:375, 1], right)
    assert np.all(lanes[375:, 1] == right[-1])  # at rest where it ended


def test_a_replay_goes_silent_at_its_end_or_loops() -> None:
    frames = np.random.default_rng(1).random((3, 2, 301)).astype(np.float32)
    once = ReplaySource(frames)
    got = [once.read(0.0) for _ in range(4)]
    assert [g is None for g in got] == [False, False, False, True]
    assert np.array_equal(got[1].values, frames[1]) and got[1].seq == 1
    looped = ReplaySource(frames, loop=True)
    seqs = [looped.read(0.0).seq for _ in range(7)]
    assert seqs == [0, 1, 2, 0, 1, 2, 0] and looped.passes == 2
    st = looped.status()
    assert (st.kind, st.can_inject, st.position, st.looping) == ("replay", False, (1, 3), True)
    assert "cannot touch" in st.note


def test_a_replay_can_say_which_patch_delivered() -> None:
    frames = np.zeros((2, 2, 301), np.float32)
    src = ReplaySource(frames, valid=np.array([[True, False], [False, False]]))
    assert src.read(0.0).valid == (True, False)
    assert src.read(0.0) is None  # neither patch delivered


def test_npy_files_replay_and_bad_files_are_refused_in_one_line(tmp_path) -> None:
    frames = np.random.default_rng(2).random((5, 2, 301)).astype(np.float32)
    np.save(tmp_path / "f.npy", frames)
    src = open_source(parse_source(f"replay:{tmp_path / 'f.npy'}"))
    assert np.array_equal(src.read(0.0).values, frames[0])
    np.save(tmp_path / "bad.npy", np.zeros((5, 301)))
    with pytest.raises(SourceError, match=r"\(T, 2, 301\)"):
        open_replay(tmp_path / "bad.npy")
    (tmp_path / "junk.npy").write_bytes(b"not numpy")
    with pytest.raises(SourceError, match="not a readable"):
        open_replay(tmp_path / "junk.npy")
    with pytest.raises(SourceError, match="no such"):
        open_replay(tmp_path / "missing")
    (tmp_path / "x.txt").write_text("")
    with pytest.raises(SourceError, match="store folder or a .npy"):
        open_replay(tmp_path / "x.txt")


@pytest.mark.parametrize(
    ("text", "spec"),
    [
        ("sim", SourceSpec("sim")),
        ("replay:/d/s", SourceSpec("replay", "/d/s")),
        ("udp://127.0.0.1:9870", SourceSpec("udp", "udp://127.0.0.1:9870")),
        ("bag:run.mcap", SourceSpec("bag", "run.mcap")),
    ],
)
def test_sources_are_named_as_on_the_command_line(text: str, spec: SourceSpec) -> None:
    assert parse_source(text) == spec
    assert str(spec) == text


@pytest.mark.parametrize("text", ["", "simulation", "replay:", "udp://host", "ftp:x", "tcp://a:1"])
def test_an_unknown_source_lists_the_valid_ones(text: str) -> None:
    with pytest.raises(SourceError, match="udp://HOST:PORT"):
        parse_source(text)
