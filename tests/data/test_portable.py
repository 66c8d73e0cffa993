from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from smi_console.data import Store, export_dataset, import_dataset, import_new_store
from smi_console.errors import CorruptFileError, SchemaVersionError, StoreError, UnknownNameError
from tests.data.conftest import snapshot
from tests.data.workers import synthetic


@pytest.fixture
def exported(store, tmp_path):
    store.tag(2, "reviewed")
    store.delete(7)
    summary = export_dataset(store, tmp_path / "ds.npz")
    assert summary.n_trajectories == 12 and summary.n_bytes == summary.path.stat().st_size
    return summary.path


def test_export_then_import_is_loss_free(store, exported, tmp_path):
    import_new_store(exported, tmp_path / "copy")
    with Store.open(tmp_path / "copy") as copy:
        assert copy.records(include_deleted=True) == store.records(include_deleted=True)
        for r in store.records(include_deleted=True):
            assert copy.get(r.id).signals.tobytes() == store.get(r.id).signals.tobytes()
        assert copy.data_hash() == store.data_hash()
        assert copy.record(7).deleted and copy.record(2).meta.tags[-1] == "reviewed"
        assert copy.check().ok


def test_a_compressed_export_round_trips_too_and_is_smaller(tmp_path):
    t = np.linspace(0, 1, 375, dtype=np.float32)[:, None]
    smooth = np.clip(0.5 + 0.4 * np.sin(6 * t + np.arange(301) / 50), 0, 1).astype(np.float32)
    with Store.create(tmp_path / "a") as a:
        a.append_many([(smooth, synthetic(k)[1]) for k in range(3)])
        small = export_dataset(a, tmp_path / "small.npz", compress=True)
        plain = export_dataset(a, tmp_path / "plain.npz")
        assert small.n_bytes < plain.n_bytes
        import_new_store(small.path, tmp_path / "b")
        with Store.open(tmp_path / "b") as b:
            assert b.data_hash() == a.data_hash() and b.check().ok


def test_the_exported_file_is_a_plain_npz_without_pickle(store, exported):
    with np.load(exported, allow_pickle=False) as z:
        steps, signals, labels = z["steps"], z["signals"], z["labels"]
        meta = json.loads(z["metadata.json"])
        assert z["ids"].tolist() == list(range(1, 13))
    assert signals.dtype == np.float32 and signals.shape == (12 * 375, 301)
    X = signals.reshape(12, 375, 301)
    assert np.array_equal(X[4], store.get(5).signals) and steps.tolist() == [375] * 12
    assert labels[4] == store.record(5).label and meta["trajectories"][6]["deleted"] is True


def test_import_can_mark_sources_imported_and_drop_deleted(store, exported, tmp_path):
    with Store.create(tmp_path / "copy") as copy:
        ids = import_dataset(exported, copy, mark_imported=True, include_deleted=False)
        assert ids == [i for i in range(1, 13) if i != 7]
        assert copy.counts("source") == {"sim": 0, "recorded": 0, "imported": 11}


def test_import_into_a_non_empty_store_gives_new_ids(store, exported, tmp_path):
    with Store.create(tmp_path / "other") as other:
        other.append(*synthetic(99))
        ids = import_dataset(exported, other)
        assert ids == list(range(2, 14))
        assert other.get(2).signals.tobytes() == store.get(1).signals.tobytes()
        assert other.record(8).deleted and other.check().ok


def test_importing_what_the_store_holds_adds_nothing_and_says_so(store, exported, caplog):
    """Importing the same export twice used to double the data."""
    before = snapshot(store)
    with caplog.at_level("WARNING"):
        assert import_dataset(exported, store) == []
    assert snapshot(store) == before
    assert "12 trajectories" in caplog.text and "skipped" in caplog.text


def test_export_leaves_no_temporary_file_behind(store, exported):
    assert sorted(p.name for p in exported.parent.iterdir() if p.suffix != "") == ["ds.npz"]


def _rewrite(src: Path, dst: Path, edit) -> Path:
    """Copy an exported file, letting ``edit(name, bytes)`` change each member."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = edit(item.filename, zin.read(item.filename))
            if data is not None:
                zout.writestr(item.filename, data)
    return dst


def _meta_edit(change):
    def edit(name: str, data: bytes) -> bytes:
        if name != "metadata.json":
            return data
        meta = json.loads(data)
        change(meta)
        return json.dumps(meta).encode()

    return edit


def _flip_signal_byte(name: str, data: bytes) -> bytes:
    if name != "signals.npy":
        return data
    b = bytearray(data)
    b[len(b) // 3] ^= 0x40
    return bytes(b)


def _labels_edit(name: str, data: bytes) -> bytes:
    if name != "labels.npy":
        return data
    buf = io.BytesIO()
    np.save(buf, np.asarray(["push"] * 12))
    return buf.getvalue()


def _set(path: str, value):
    def change(meta):
        target, key = meta, path.split(".")
        for k in key[:-1]:
            target = target[int(k)] if k.isdigit() else target[k]
        target[key[-1]] = value

    return change


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _bomb(src: Path, dst: Path) -> Path:
    """metadata.json padded with 80 MB of spaces: a few hundred KB compressed."""
    pad = b" " * (80 * 1024 * 1024)

    def edit(name: str, data: bytes) -> bytes:
        return data[:-1] + pad + data[-1:] if name == "metadata.json" else data

    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            zout.writestr(item.filename, edit(item.filename, zin.read(item.filename)))
    with zipfile.ZipFile(dst) as z:
        assert z.getinfo("metadata.json").compress_size < 1_000_000  # 80 MB inflated
    return dst


BAD_FILES = {
    "truncated": (lambda src, dst: _write(dst, src.read_bytes()[: src.stat().st_size // 2]), CorruptFileError, "not a readable"),
    "truncated-end": (lambda src, dst: _write(dst, src.read_bytes()[:-200]), CorruptFileError, "not a readable"),
    "not-a-zip": (lambda src, dst: _write(dst, b"\x00" * 4096), CorruptFileError, "not a readable"),
    "flipped-signal-byte": (lambda src, dst: _rewrite(src, dst, _flip_signal_byte), CorruptFileError, "trajectory 4 does not match"),
    "wrong-labels": (lambda src, dst: _rewrite(src, dst, _labels_edit), CorruptFileError, "labels.npy disagrees"),
    "no-metadata": (lambda src, dst: _rewrite(src, dst, lambda n, d: None if n == "metadata.json" else d), CorruptFileError, "no metadata.json"),
    "no-signals": (lambda src, dst: _rewrite(src, dst, lambda n, d: None if n == "signals.npy" else d), CorruptFileError, "no signals.npy"),
    "newer-version": (lambda src, dst: _rewrite(src, dst, _meta_edit(_set("format_version", 9))), SchemaVersionError, "format version 9"),
    "unknown-slug": (lambda src, dst: _rewrite(src, dst, _meta_edit(_set("trajectories.11.label", "wave"))), UnknownNameError, "wave"),
    "missing-field": (lambda src, dst: _rewrite(src, dst, _meta_edit(lambda m: m["trajectories"][3].pop("side"))), CorruptFileError, "trajectory 3 is incomplete"),
    "wrong-length": (lambda src, dst: _rewrite(src, dst, _meta_edit(_set("trajectories.0.steps", 374))), CorruptFileError, "steps.npy disagrees"),
    "other-format": (lambda src, dst: _rewrite(src, dst, _meta_edit(_set("format", "something-else"))), CorruptFileError, "not an smi-console-dataset"),
    "no-version": (lambda src, dst: _rewrite(src, dst, _meta_edit(lambda m: m.pop("format_version"))), CorruptFileError, "no valid format_version"),
    "metadata-bomb": (_bomb, CorruptFileError, "inflates to"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_a_bad_import_file_gets_a_clear_error_and_changes_nothing(store, exported, tmp_path, case):
    make, error, match = BAD_FILES[case]
    bad = make(exported, tmp_path / f"{case}.npz")
    before = snapshot(store)
    with pytest.raises(error, match=match):
        import_dataset(bad, store)
    assert snapshot(store) == before
    with pytest.raises(error, match=match):
        import_new_store(bad, tmp_path / "new")
    assert not (tmp_path / "new").exists()


def test_importing_a_missing_file_says_so(store, tmp_path):
    with pytest.raises(StoreError, match="no such file"):
        import_dataset(tmp_path / "nope.npz", store)


def test_round_trip_keeps_odd_lengths_in_a_free_length_store(tmp_path):
    with Store.create(tmp_path / "a", steps=None) as a:
        a.append_many([synthetic(1, steps=3), synthetic(2, steps=500)])
        export_dataset(a, tmp_path / "a.npz")
        import_new_store(tmp_path / "a.npz", tmp_path / "b")
        with Store.open(tmp_path / "b") as b:
            assert b.steps is None and [r.steps for r in b.records()] == [3, 500]
            assert b.data_hash() == a.data_hash()


def test_export_to_a_folder_or_into_a_missing_one_says_what_to_give(store, tmp_path):
    out = tmp_path / "exports"
    out.mkdir()
    with pytest.raises(StoreError, match="give the export a file name"):
        export_dataset(store, out)
    with pytest.raises(StoreError, match="does not exist"):
        export_dataset(store, out / "missing" / "ds.npz")
    assert list(out.iterdir()) == []
