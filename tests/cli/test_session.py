"""``session export`` and ``dataset import-bag`` end to end: exit codes, one-line errors,
inputs byte-identical afterwards."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

from smi_console.cli import main
from smi_console.data import Store
from tests.data.workers import synthetic

SIDECARS = ("-wal", "-shm")  # SQLite's: a WAL reader creates them


def digest(path: Path) -> dict[str, str]:
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return {
        str(p): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in files
        if not p.name.endswith(SIDECARS)
    }


@pytest.fixture
def store(tmp_path: Path) -> Path:
    with Store.create(tmp_path / "store") as s:
        s.append_many([synthetic(seed) for seed in range(4)])
    return tmp_path / "store"


@pytest.mark.parametrize("fmt", ["rosbag2", "mcap"])
def test_export_then_import_bag_round_trips_and_leaves_inputs_alone(store, tmp_path, capsys, fmt):
    before = digest(store)
    out = tmp_path / "bag"
    assert (
        main(["session", "export", str(store), "--format", fmt, "--out", str(out), "--no-progress"])
        == 0
    )
    assert f"wrote 4 trajectories (1500 frames) to {out}" in capsys.readouterr().out
    assert digest(store) == before
    bag = digest(out)
    argv = ["dataset", "import-bag", str(out), "--into", str(tmp_path / "copy"), "--no-progress"]
    assert main(argv) == 0
    assert "imported 4 trajectories" in capsys.readouterr().out and digest(out) == bag
    assert main(argv) == 0
    assert "imported 0 trajectories" in capsys.readouterr().out  # duplicates skipped
    with Store.open(store) as a, Store.open(tmp_path / "copy") as b:
        assert a.records() == b.records() and a.data_hash() == b.data_hash()


def test_foxglove_export_takes_ids_and_a_limit(store, tmp_path, capsys):
    argv = ["session", "export", str(store), "--format", "foxglove", "--no-progress",
            "--out", str(tmp_path / "fx.mcap"), "--ids", "4,2,3", "--limit", "2"]  # fmt: skip
    assert main(argv) == 0
    assert "wrote 2 trajectories (750 frames)" in capsys.readouterr().out
    assert (tmp_path / "fx.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"


def test_a_foxglove_export_with_a_model_carries_the_live_loop_s_output(store, tmp_path, capsys):
    """--model plays the trajectories through the live loop (the shipped model): every
    tick of the timeline gets both patches' probabilities and commands."""
    import json

    from mcap.reader import make_reader

    from smi_console.server.bootstrap import shipped_model_dir

    out = tmp_path / "fx.mcap"
    argv = ["session", "export", str(store), "--format", "foxglove", "--no-progress",
            "--out", str(out), "--limit", "2", "--model", str(shipped_model_dir())]  # fmt: skip
    assert main(argv) == 0
    with out.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        counts = {
            c.topic: summary.statistics.channel_message_counts[c.id]
            for c in summary.channels.values()
        }
        probs = [
            json.loads(m.data) for _, _, m in reader.iter_messages(["/smi/probabilities/left"])
        ]
    assert counts["/smi/probabilities/left"] == counts["/smi/command/right"] == 750
    skin = counts["/smi/skin/left"] + counts["/smi/skin/right"]
    assert skin == 750  # each trajectory on its own patch, one after the other
    p = probs[-1]
    total = sum(v for k, v in p.items() if k not in ("timestamp", "top"))
    assert abs(total - 1.0) < 1e-3  # a distribution over the classes, keyed by name
    assert main(argv[:-2] + ["--format", "mcap", "--out", str(tmp_path / "b"), "--model", "x"]) == 2
    assert "--model needs --format foxglove" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["session", "export", "{store}", "--format", "mcap", "--out", "{tmp}"], "exists"),
        (["session", "export", "{store}", "--format", "mcap", "--out", "{tmp}/b", "--ids", "9"], "unknown trajectory id 9; valid: 1, 2, 3, 4"),
        (["session", "export", "{store}", "--format", "mcap", "--out", "{tmp}/b", "--ids", "1,x"], "comma-separated integers"),
        (["session", "export", "{store}", "--format", "mcap", "--out", "{tmp}/b", "--limit", "0"], "--limit must be a positive"),
        (["session", "export", "{store}", "--format", "rosbag2", "--out", "{tmp}/no/b"], "does not exist"),
        (["session", "export", "{store}", "--format", "foxglove", "--out", "{store}/x.mcap"], "lies inside the store"),
        (["dataset", "import-bag", "{tmp}/junk.db3", "--into", "{tmp}/c"], "not a readable rosbag2 bag"),
        (["dataset", "import-bag", "{tmp}/nope", "--into", "{tmp}/c"], "no bag at"),
        (["dataset", "import-bag", "{bag}", "--into", "{tmp}/c", "--label-topic", "/x"], "unknown topic in"),
    ],
    ids=["out-exists", "unknown-id", "bad-ids", "bad-limit", "no-folder", "out-in-store", "junk-bag", "no-bag", "no-topic"],
)  # fmt: skip
def test_bad_input_is_one_line_exit_2_and_changes_nothing(store, tmp_path, capsys, argv, words):
    bag = tmp_path / "bag"
    if "{bag}" in argv:
        write = ["session", "export", str(store), "--format", "mcap", "--out", str(bag)]
        assert main([*write, "--no-progress"]) == 0
    (tmp_path / "junk.db3").write_bytes(b"not a database" * 100)
    args = [a.format(store=store, tmp=tmp_path, bag=bag) for a in argv]
    before = {p: digest(p) for p in (store, bag, tmp_path / "junk.db3") if p.exists()}
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err
    assert words in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert {p: digest(p) for p in before} == before
    assert not (tmp_path / "c").exists() and not (tmp_path / "b").exists()


def test_session_export_has_its_own_help_listing_the_formats(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["session", "export", "--help"])
    assert exit_info.value.code == 0 and "{rosbag2,mcap,foxglove}" in capsys.readouterr().out
