"""Bad input gets a clear error and changes nothing."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from smi_console.data import Store, TrajectoryMeta
from smi_console.errors import (
    CorruptFileError,
    InvalidFrameError,
    SchemaVersionError,
    ShapeError,
    StoreError,
    UnknownNameError,
)
from tests.data.conftest import snapshot
from tests.data.workers import synthetic

GOOD, META = synthetic(100)


def _with(value: float, at: tuple[int, int] = (10, 20)) -> np.ndarray:
    x = GOOD.copy()
    x[at] = value
    return x


@pytest.mark.parametrize(
    ("signals", "error", "match"),
    [
        (GOOD[:374], ShapeError, r"expected shape \(375, 301\)"),
        (GOOD[:, :300], ShapeError, r"\(\.\.\., 301\)"),
        (GOOD[0], ShapeError, r"expected shape \(375, 301\)"),
        (GOOD[None], ShapeError, r"expected shape \(375, 301\)"),
        (_with(np.nan), InvalidFrameError, "NaN or inf"),
        (_with(np.inf), InvalidFrameError, "NaN or inf"),
        (_with(1.5), InvalidFrameError, r"\[0, 1\]"),
        (_with(-0.01), InvalidFrameError, r"\[0, 1\]"),
        (GOOD.astype(str), InvalidFrameError, "numbers"),
    ],
    ids=["short", "narrow", "1d", "3d", "nan", "inf", "above-1", "below-0", "strings"],
)
def test_bad_signals_are_rejected_and_change_nothing(store, signals, error, match):
    before = snapshot(store)
    with pytest.raises(error, match=match):
        store.append(signals, META)
    with pytest.raises(error, match=match):  # one bad item spoils the whole batch
        store.append_many([synthetic(200), (signals, META), synthetic(201)])
    assert snapshot(store) == before


@pytest.mark.parametrize(
    ("meta", "match"),
    [
        ({"label": "push", "side": "right", "params": {"f": object()}}, "JSON-serialisable"),
        ({"label": "push", "side": "right", "params": {"f": float("nan")}}, "JSON-serialisable"),
        ({"label": "push", "side": "right", "tags": ("a,b",)}, "invalid tag"),
        ({"label": "push", "side": "right", "operator": " "}, "operator"),
        ({"label": "push", "side": "right", "seed": 1.5}, "seed"),
        ({"label": "push", "side": "right", "onset_step": -3}, "onset_step"),
        ({"label": "push", "side": "right", "action_step": -1}, "action_step"),
        ({"label": "push", "side": "right", "action_step": 1.5}, "action_step"),
        ({"label": "push", "side": "right", "action_step": True}, "action_step"),
    ],
)
def test_bad_metadata_is_rejected_and_changes_nothing(store, meta, match):
    before = snapshot(store)
    with pytest.raises(StoreError, match=match):
        store.append(GOOD, TrajectoryMeta(**meta))
    with pytest.raises(StoreError, match="TrajectoryMeta"):
        store.append(GOOD, {"label": "push", "side": "right"})  # type: ignore[arg-type]
    assert snapshot(store) == before


def test_unknown_class_slugs_are_rejected_with_the_valid_list(store):
    with pytest.raises(UnknownNameError, match="torque-left, torque-right"):
        TrajectoryMeta(label="wave", side="right")
    before = snapshot(store)
    with pytest.raises(UnknownNameError, match="no-touch"):
        store.relabel(1, "no_touch")
    with pytest.raises(UnknownNameError, match="contact-motion class"):
        store.arrays(classes=("push", "wave"))
    assert snapshot(store) == before


def test_huge_seeds_round_trip_exactly(store):
    _, meta = synthetic(3)
    big = TrajectoryMeta(label="push", side="left", seed=2**100 + 7)
    tid = store.append(GOOD, big)
    assert store.record(tid).meta.seed == 2**100 + 7 and meta.seed == 3


def _close(store: Store):
    path = store.path
    store.close()  # checkpoints the WAL: everything is in store.sqlite
    return path, path / "store.sqlite"


def test_a_truncated_store_file_is_reported_as_corrupt(store):
    path, db = _close(store)
    data = db.read_bytes()
    db.write_bytes(data[: len(data) // 2])
    with pytest.raises(CorruptFileError, match="corrupt or truncated"):
        with Store.open(path) as s:
            s.records()


def test_a_store_file_that_is_not_a_database_is_reported_as_corrupt(store):
    path, db = _close(store)
    db.write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(CorruptFileError):
        Store.open(path)


@pytest.mark.parametrize(
    ("version", "match"),
    [("3", "version 3 .newer.*versions 1 to 2: upgrade"), ("0", "version 0 .older.*1 to 2$")],
)
def test_a_newer_or_unknown_older_schema_version_is_refused(store, version, match):
    path, db = _close(store)
    with sqlite3.connect(db) as conn:
        conn.execute("UPDATE info SET value = ? WHERE key = 'schema_version'", (version,))
    conn.close()
    with pytest.raises(SchemaVersionError, match=match):
        Store.open(path)
    with pytest.raises(SchemaVersionError, match=match):
        Store.open(path, readonly=True)


def test_a_damaged_signal_blob_is_caught_by_get_and_check(store):
    path, db = _close(store)
    with sqlite3.connect(db) as conn:
        (blob,) = conn.execute("SELECT data FROM signals WHERE trajectory_id = 4").fetchone()
        bad = bytearray(blob)
        bad[len(bad) // 2] ^= 0xFF
        conn.execute("UPDATE signals SET data = ? WHERE trajectory_id = 4", (bytes(bad),))
    conn.close()
    with Store.open(path) as s:
        with pytest.raises(CorruptFileError, match="trajectory 4"):
            s.get(4)
        assert np.array_equal(s.get(5).signals, synthetic(4)[0])  # others still readable
        report = s.check()
    assert not report.ok and report.n_signals_verified == 11
    assert any("trajectory 4" in p for p in report.problems)


def test_check_reports_missing_signals_orphan_rows_and_stray_files(store):
    path, db = _close(store)
    with sqlite3.connect(db) as conn:  # foreign keys are off in a plain connection
        conn.execute("DELETE FROM signals WHERE trajectory_id = 2")
        conn.execute("INSERT INTO tags VALUES (999, 'orphan')")
    conn.close()
    (path / "leftover.tmp").write_bytes(b"x")
    with Store.open(path) as s:
        report = s.check()
        with pytest.raises(StoreError, match="signals are missing"):
            s.get(2)
    text = "\n".join(report.problems)
    assert not report.ok
    assert "trajectory 2: signals are missing" in text
    assert "orphan row in tags" in text
    assert "unexpected file in the store directory: leftover.tmp" in text
    assert "problem(s)" in str(report)


def test_a_healthy_store_checks_ok(store):
    store.delete(3)
    report = store.check()
    assert report.ok and report.problems == ()
    assert (report.n_trajectories, report.n_deleted, report.n_signals_verified) == (12, 1, 12)
