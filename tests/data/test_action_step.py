"""``action_step`` (schema v2): stored, exported, and read from or migrated into v1 stores."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sqlite3
import zipfile
from pathlib import Path

import numpy as np
import pytest

from smi_console.data import Store, TrajectoryMeta, export_dataset, import_new_store
from smi_console.data.schema import FORMAT_NAME, PAGE_SIZE
from smi_console.errors import StoreError, UnknownNameError
from tests.data.workers import synthetic

# The layout of schema version 1, as released: ``trajectories`` has no action_step.
V1_DDL: tuple[str, ...] = (
    "CREATE TABLE info (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    """CREATE TABLE trajectories (
        id            INTEGER PRIMARY KEY AUTOINCREMENT,
        label         TEXT    NOT NULL,
        side          TEXT    NOT NULL,
        support       TEXT    NOT NULL,
        operator      TEXT    NOT NULL,
        source        TEXT    NOT NULL,
        seed          TEXT,
        onset_step    INTEGER,
        prior_label   TEXT,
        params        TEXT    NOT NULL,
        created       REAL    NOT NULL,
        deleted       INTEGER NOT NULL DEFAULT 0 CHECK (deleted IN (0, 1)),
        steps         INTEGER NOT NULL CHECK (steps > 0),
        width         INTEGER NOT NULL CHECK (width > 0),
        signal_sha256 TEXT    NOT NULL
    )""",
    """CREATE TABLE signals (
        trajectory_id INTEGER PRIMARY KEY REFERENCES trajectories (id),
        codec         TEXT NOT NULL,
        data          BLOB NOT NULL
    )""",
    """CREATE TABLE tags (
        trajectory_id INTEGER NOT NULL REFERENCES trajectories (id),
        tag           TEXT    NOT NULL,
        UNIQUE (trajectory_id, tag)
    )""",
    """CREATE TABLE undo_log (
        seq           INTEGER PRIMARY KEY AUTOINCREMENT,
        op            TEXT    NOT NULL,
        trajectory_id INTEGER NOT NULL REFERENCES trajectories (id),
        before        TEXT    NOT NULL,
        after         TEXT    NOT NULL,
        at            REAL    NOT NULL,
        undone        INTEGER NOT NULL DEFAULT 0 CHECK (undone IN (0, 1))
    )""",
    "CREATE INDEX trajectories_label ON trajectories (label)",
    "CREATE INDEX tags_tag ON tags (tag)",
)
V1_COLUMNS = (
    "id, label, side, support, operator, source, seed, onset_step, prior_label, params, "
    "created, deleted, steps, width, signal_sha256"
)


def make_v1_store(directory: Path, source: Path) -> Path:
    """A schema v1 store in ``directory`` holding the rows and signals of store ``source``."""
    directory.mkdir()
    conn = sqlite3.connect(directory / "store.sqlite", isolation_level=None)
    try:
        conn.execute(f"PRAGMA page_size = {PAGE_SIZE}")
        conn.execute("PRAGMA journal_mode = WAL")
        conn.execute("BEGIN")
        for stmt in V1_DDL:
            conn.execute(stmt)
        info = {"format": FORMAT_NAME, "schema_version": "1", "created": "1700000000.0"}
        info |= {"steps": "375", "width": "301", "codec": "shuffle-zlib"}
        conn.executemany("INSERT INTO info VALUES (?, ?)", info.items())
        conn.execute("COMMIT")
        conn.execute("ATTACH DATABASE ? AS src", (str(source / "store.sqlite"),))
        conn.execute("BEGIN")
        conn.execute(
            f"INSERT INTO trajectories ({V1_COLUMNS}) SELECT {V1_COLUMNS} FROM src.trajectories"
        )
        conn.execute("INSERT INTO signals SELECT * FROM src.signals")
        conn.execute("INSERT INTO tags SELECT * FROM src.tags")
        conn.execute("COMMIT")
        conn.execute("DETACH DATABASE src")
    finally:
        conn.close()
    return directory


@pytest.fixture
def v1(store, tmp_path) -> Path:
    """A v1 store with the 12 trajectories of the ``store`` fixture (trajectory 3 tagged)."""
    store.tag(3, "reviewed")
    store.close()
    return make_v1_store(tmp_path / "v1", store.path)


def _layout(directory: Path) -> tuple[str, bool]:
    """``(info.schema_version, whether trajectories has an action_step column)``."""
    conn = sqlite3.connect(directory / "store.sqlite")
    try:
        (version,) = conn.execute("SELECT value FROM info WHERE key = 'schema_version'").fetchone()
        columns = [row[1] for row in conn.execute("PRAGMA table_info(trajectories)")]
    finally:
        conn.close()
    return version, "action_step" in columns


def _sha256(directory: Path) -> str:
    return hashlib.sha256((directory / "store.sqlite").read_bytes()).hexdigest()


def _with_action(seed: int, action_step: int | None) -> tuple[np.ndarray, TrajectoryMeta]:
    signals, meta = synthetic(seed)
    return signals, dataclasses.replace(meta, onset_step=10, action_step=action_step)


def test_a_new_store_is_schema_v2_with_an_action_step_column(tmp_path):
    with Store.create(tmp_path / "s") as s:
        assert s.schema_version == 2 and str(s.check()).startswith("ok: schema v2,")
    assert _layout(tmp_path / "s") == ("2", True)


def test_action_step_round_trips_through_every_read(tmp_path):
    with Store.create(tmp_path / "s") as s:
        ids = s.append_many(
            [_with_action(0, 40), _with_action(1, None), _with_action(2, np.int64(0))]
        )
        expected = {ids[0]: 40, ids[1]: None, ids[2]: 0}
        assert {r.id: r.meta.action_step for r in s.records()} == expected
        assert {r.id: r.meta.action_step for r in s.arrays().records} == expected
        assert s.get(ids[0]).record.meta.action_step == 40
        assert type(s.record(ids[2]).meta.action_step) is int
        assert s.record(ids[0]).meta.onset_step == 10 and s.check().ok
    with Store.open(tmp_path / "s", readonly=True) as s:
        assert {r.id: r.meta.action_step for r in s.records()} == expected


@pytest.mark.parametrize("readonly", [True, False], ids=["readonly", "writable"])
def test_reading_a_v1_store_gives_no_action_step_and_writes_nothing(v1, tmp_path, readonly):
    before = _sha256(v1)
    with Store.open(v1, readonly=readonly) as s:
        assert s.schema_version == 1 and len(s) == 12
        recs = s.records()
        assert [r.meta.action_step for r in recs] == [None] * 12
        assert s.record(3).meta.tags == ("reviewed",)
        assert np.array_equal(s.get(5).signals, synthetic(4)[0])
        assert s.arrays().X.shape == (12, 375, 301)
        report = s.check()
        assert report.ok and report.schema_version == 1
        assert str(report).startswith("ok: schema v1 (becomes v2 on the next write),")
        export_dataset(s, tmp_path / "v1.npz")
    assert _sha256(v1) == before and _layout(v1) == ("1", False)
    with zipfile.ZipFile(tmp_path / "v1.npz") as zf:
        meta = json.loads(zf.read("metadata.json"))
    assert meta["store_schema_version"] == 1
    assert [t["action_step"] for t in meta["trajectories"]] == [None] * 12


WRITES = {
    "append": lambda s: s.append(*_with_action(100, 42)),
    "append_many": lambda s: s.append_many([_with_action(100, 42)]),
    "relabel": lambda s: s.relabel(1, "push"),
    "tag": lambda s: s.tag(2, "checked"),
    "untag": lambda s: s.untag(3, "reviewed"),
    "delete": lambda s: s.delete(4),
}


@pytest.mark.parametrize("write", list(WRITES))
def test_the_first_write_migrates_a_v1_store_to_v2(v1, write):
    with Store.open(v1) as s:
        WRITES[write](s)
        assert s.schema_version == 2
        recs = s.records(include_deleted=True)
        assert [r.meta.action_step for r in recs[:12]] == [None] * 12
        assert s.check().ok
    assert _layout(v1) == ("2", True)
    if write.startswith("append"):
        with Store.open(v1, readonly=True) as s:
            assert s.record(13).meta.action_step == 42 and s.record(13).meta.onset_step == 10


def test_undo_after_the_migration_still_works(v1):
    with Store.open(v1) as s:
        s.relabel(1, "push")
        assert s.undo().op == "relabel" and s.record(1).label == synthetic(0)[1].label


def test_a_write_that_fails_leaves_a_v1_store_as_it_was(v1):
    before = _sha256(v1)
    with Store.open(v1) as s:
        with pytest.raises(UnknownNameError, match="trajectory id"):
            s.relabel(99, "push")  # fails inside the write transaction: rolled back
        with pytest.raises(StoreError, match="action_step"):
            s.append(*_with_action(100, -1))  # fails before the transaction starts
        assert s.schema_version == 1 and len(s) == 12
    assert _layout(v1) == ("1", False) and _sha256(v1) == before


def test_a_store_migrated_by_another_connection_is_read_and_written_with_the_column(v1):
    with (
        Store.open(v1, readonly=True) as reader,
        Store.open(v1) as first,
        Store.open(v1) as second,
    ):
        assert reader.records()[0].meta.action_step is None
        first.append(*_with_action(100, 5))  # migrates
        assert reader.record(13).meta.action_step == 5  # reader opened it as v1
        second.append(*_with_action(101, 6))  # opened as v1; must not migrate twice
        assert second.schema_version == 2 and reader.schema_version == 1
        assert [r.meta.action_step for r in reader.records()[-2:]] == [5, 6]
        assert second.check().ok


def test_an_invalid_action_step_written_behind_the_stores_back_is_reported(tmp_path):
    with Store.create(tmp_path / "s") as s:
        s.append(*_with_action(0, 7))
        with sqlite3.connect(tmp_path / "s" / "store.sqlite") as conn:
            conn.execute("UPDATE trajectories SET action_step = -4")
        conn.close()
        report = s.check()
    assert not report.ok and report.problems == ("trajectory 1: invalid action_step -4",)


def _export_without_action_step(src: Path, dst: Path) -> Path:
    """What an exporter from before action_step wrote: the same file without the key."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "metadata.json":
                meta = json.loads(data)
                for entry in meta["trajectories"]:
                    del entry["action_step"]
                data = json.dumps(meta).encode()
            zout.writestr(item.filename, data)
    return dst


def test_export_and_import_carry_action_step_and_older_files_import_as_none(tmp_path):
    with Store.create(tmp_path / "a") as a:
        a.append_many([_with_action(0, 33), _with_action(1, None), _with_action(2, 0)])
        export_dataset(a, tmp_path / "a.npz")
        originals = a.records()
    with zipfile.ZipFile(tmp_path / "a.npz") as zf:
        meta = json.loads(zf.read("metadata.json"))
    assert meta["format_version"] == 1 and meta["store_schema_version"] == 2
    assert [t["action_step"] for t in meta["trajectories"]] == [33, None, 0]

    import_new_store(tmp_path / "a.npz", tmp_path / "b")
    with Store.open(tmp_path / "b") as b:
        assert b.records() == originals

    old = _export_without_action_step(tmp_path / "a.npz", tmp_path / "old.npz")
    import_new_store(old, tmp_path / "c")
    with Store.open(tmp_path / "c") as c:
        assert [r.meta.action_step for r in c.records()] == [None] * 3
        assert [r.meta.onset_step for r in c.records()] == [10] * 3
