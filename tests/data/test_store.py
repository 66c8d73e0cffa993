from __future__ import annotations

import threading

import numpy as np
import pytest

from smi_console.classes import CLASS_SLUGS
from smi_console.data import Store, TrajectoryMeta
from smi_console.data.codec import signal_hash
from smi_console.errors import ShapeError, StoreError, UnknownNameError
from tests.data.workers import synthetic


def test_appended_trajectory_reads_back_byte_identical_with_the_same_metadata(tmp_path):
    signals, meta = synthetic(5)
    with Store.create(tmp_path / "s") as store:
        tid = store.append(signals, meta)
    with Store.open(tmp_path / "s", readonly=True) as store:
        got, record = store.get(tid)
    assert got.dtype == np.float32 and got.tobytes() == signals.tobytes()
    assert record.meta == meta and record.id == tid and not record.deleted
    assert record.steps == 375 and record.signal_sha256 == signal_hash(signals)


@pytest.mark.parametrize("codec", ["shuffle-zlib", "raw"])
def test_both_codecs_are_loss_free(tmp_path, codec):
    signals = np.linspace(0, 1, 375 * 301, dtype=np.float32).reshape(375, 301)
    with Store.create(tmp_path / "s", codec=codec) as store:
        tid = store.append(signals, TrajectoryMeta(label="push", side="left"))
        assert store.get(tid).signals.tobytes() == signals.tobytes()


def test_compressed_store_is_smaller_than_raw_signals_for_smooth_data(tmp_path):
    t = np.linspace(0, 1, 375, dtype=np.float32)[:, None]
    signals = np.clip(0.5 + 0.4 * np.sin(6 * t + np.arange(301) / 50), 0, 1).astype(np.float32)
    sizes = {}
    for codec in ("shuffle-zlib", "raw"):
        with Store.create(tmp_path / codec, codec=codec) as store:
            for _ in range(4):
                store.append(signals, TrajectoryMeta(label="push", side="left"))
        sizes[codec] = (tmp_path / codec / "store.sqlite").stat().st_size + (
            (tmp_path / codec / "store.sqlite-wal").stat().st_size
            if (tmp_path / codec / "store.sqlite-wal").exists()
            else 0
        )
    assert sizes["shuffle-zlib"] < 0.8 * sizes["raw"]


def test_append_many_returns_increasing_ids_and_ids_are_never_reused(store):
    ids = [r.id for r in store.records()]
    assert ids == list(range(1, 13))
    store.delete(12)
    assert store.append(*synthetic(99)) == 13


def test_records_filter_by_every_field(store):
    metas = {s: synthetic(s)[1] for s in range(12)}
    for field in ("label", "side", "operator", "support", "source"):
        value = getattr(metas[3], field)
        got = store.records(**{field: value})
        want = [s + 1 for s, m in metas.items() if getattr(m, field) == value]
        assert [r.id for r in got] == want
    assert [r.id for r in store.records(tag="synthetic")] == [1, 5, 9]
    assert store.records(label="push", side="left", operator="nobody") == []


def test_records_reject_an_unknown_filter_value_listing_the_valid_ones(store):
    with pytest.raises(UnknownNameError, match="torque-left"):
        store.records(label="wave")
    with pytest.raises(UnknownNameError, match="elastomer"):
        store.records(support="wood")


def test_arrays_stack_signals_with_label_indices(store):
    X, y, recs = store.arrays()
    assert X.shape == (12, 375, 301) and X.dtype == np.float32 and y.dtype == np.int64
    for x, label, r in zip(X, y, recs, strict=True):
        assert np.array_equal(x, synthetic(r.meta.seed)[0])
        assert CLASS_SLUGS[label] == r.label


def test_arrays_with_classes_select_and_index_into_that_order(store):
    classes = ("torque-right", "torque-left")  # seeds 1 and 0
    X, y, recs = store.arrays(classes=classes)
    assert [r.id for r in recs] == [1, 2] and y.tolist() == [1, 0]
    with pytest.raises(UnknownNameError):
        store.arrays([3], classes=classes)


def test_arrays_of_explicit_ids_keep_their_order_and_reject_unknown_ids(store):
    _, y, recs = store.arrays([5, 2])
    assert [r.id for r in recs] == [5, 2] and y.tolist() == [4, 1]
    with pytest.raises(UnknownNameError, match="trajectory id"):
        store.arrays([5, 400])


def test_arrays_of_an_empty_store_have_zero_rows(tmp_path):
    with Store.create(tmp_path / "s") as store:
        X, y, recs = store.arrays()
    assert X.shape == (0, 375, 301) and y.shape == (0,) and recs == []


def test_store_without_fixed_length_keeps_each_length_and_refuses_to_stack_mixed(tmp_path):
    with Store.create(tmp_path / "s", steps=None) as store:
        a = store.append(*synthetic(1, steps=10))
        b = store.append(*synthetic(2, steps=20))
        assert store.get(a).signals.shape == (10, 301) and store.record(b).steps == 20
        assert store.arrays([b]).X.shape == (1, 20, 301)
        with pytest.raises(ShapeError, match="different lengths"):
            store.arrays()


def test_counts_cover_known_domains_with_zeros(store):
    counts = store.counts("label")
    assert list(counts) == list(CLASS_SLUGS) and sum(counts.values()) == 12
    assert counts["no-touch"] == 0 and counts["torque-left"] == 1
    assert store.counts("operator") == {"alice": 4, "bob": 4, "carol": 4}
    store.delete(1)
    assert store.counts("side") == {"left": 5, "right": 6}
    assert store.counts("side", include_deleted=True) == {"left": 6, "right": 6}
    with pytest.raises(UnknownNameError, match="operator"):
        store.counts("colour")  # type: ignore[arg-type]


def test_data_hash_depends_on_signals_and_labels_only(store, tmp_path):
    h = store.data_hash()
    assert h == store.data_hash(reversed([r.id for r in store.records()]))
    store.tag(3, "extra")
    assert store.data_hash() == h
    store.relabel(3, "push")
    assert store.data_hash() != h
    store.undo()
    assert store.data_hash() == h
    with Store.create(tmp_path / "again") as other:  # same content, other store
        other.append_many([synthetic(seed) for seed in range(12)])
        other.tag(3, "extra")
        assert other.data_hash() == h
    assert store.data_hash([1, 2]) != h


def test_readonly_store_refuses_every_write(store):
    with Store.open(store.path, readonly=True) as ro:
        for call in (
            lambda: ro.append(*synthetic(50)),
            lambda: ro.relabel(1, "push"),
            lambda: ro.tag(1, "x"),
            lambda: ro.delete(1),
            ro.undo,
        ):
            with pytest.raises(StoreError, match="read-only"):
                call()
        assert len(ro) == 12


def test_create_refuses_an_existing_store_unless_exist_ok(store):
    with pytest.raises(StoreError, match="already exists"):
        Store.create(store.path)
    with Store.create(store.path, exist_ok=True) as again:
        assert len(again) == 12


def test_create_refuses_a_non_empty_directory_and_open_a_missing_store(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(StoreError, match="not an empty directory"):
        Store.create(tmp_path)
    with pytest.raises(StoreError, match="no store"):
        Store.open(tmp_path / "nowhere")


def test_a_closed_store_says_so(store):
    store.close()
    store.close()
    with pytest.raises(StoreError, match="closed"):
        store.records()


def test_threads_can_share_one_store(store):
    errors: list[BaseException] = []

    def work(seed: int) -> None:
        try:
            for k in range(3):
                tid = store.append(*synthetic(100 + seed * 10 + k))
                assert store.get(tid).record.meta.seed == 100 + seed * 10 + k
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == [] and len(store) == 21 and store.check().ok
