from __future__ import annotations

import pytest

from smi_console.data import Store
from smi_console.errors import StoreError, UnknownNameError
from tests.data.conftest import snapshot


def test_relabel_changes_the_label_and_undo_restores_it(store):
    before = store.record(2).label
    store.relabel(2, "push")
    assert store.record(2).label == "push" and store.counts()["push"] == 1
    edit = store.undo()
    assert (edit.op, edit.trajectory_id, edit.before) == ("relabel", 2, {"label": before})
    assert store.record(2).label == before


def test_soft_delete_hides_a_trajectory_and_undo_brings_it_back(store):
    store.delete(4)
    assert 4 not in [r.id for r in store.records()] and len(store) == 11
    assert store.record(4).deleted and store.get(4).record.deleted  # still readable by id
    assert 4 in [r.id for r in store.records(include_deleted=True)]
    assert 4 not in [r.id for r in store.arrays().records]
    store.undo()
    assert len(store) == 12 and not store.record(4).deleted


def test_restore_is_the_inverse_of_delete(store):
    store.delete(4)
    store.restore(4)
    assert not store.record(4).deleted
    with pytest.raises(StoreError, match="not deleted"):
        store.restore(4)
    store.undo()  # undoes the restore
    assert store.record(4).deleted


def test_tag_and_untag_keep_order_and_undo_each(store):
    store.tag(2, "b", "a", "b")
    assert store.record(2).meta.tags == ("b", "a")
    store.tag(2, "a", "c")  # "a" already present: only "c" is added
    assert store.record(2).meta.tags == ("b", "a", "c")
    store.untag(2, "a")
    assert store.record(2).meta.tags == ("b", "c")
    assert [r.id for r in store.records(tag="c")] == [2]
    store.undo()
    assert set(store.record(2).meta.tags) == {"a", "b", "c"}
    store.undo()
    assert store.record(2).meta.tags == ("b", "a")


def test_undo_is_repeatable_back_to_the_start_then_refuses(store):
    start = snapshot(store)
    store.relabel(1, "pull")
    store.tag(1, "x")
    store.delete(1)
    store.relabel(2, "pull")
    assert [e.op for e in store.history()] == ["relabel", "delete", "tag", "relabel"]
    for _ in range(4):
        store.undo()
    assert snapshot(store)[:2] == start[:2]
    with pytest.raises(StoreError, match="nothing to undo"):
        store.undo()


def test_undo_after_undo_and_a_new_edit_walks_back_in_order(store):
    store.relabel(1, "pull")  # A
    store.relabel(2, "pull")  # B
    store.undo()  # undoes B
    store.relabel(3, "pull")  # C
    assert store.undo().trajectory_id == 3
    assert store.undo().trajectory_id == 1
    with pytest.raises(StoreError, match="nothing to undo"):
        store.undo()


def test_undo_log_survives_reopening(store):
    store.relabel(5, "push")
    path = store.path
    store.close()
    with Store.open(path) as again:
        assert again.undo().op == "relabel"
        assert again.record(5).label != "push"


def test_edits_on_a_deleted_trajectory_are_refused(store):
    store.delete(3)
    before = snapshot(store)
    for call in (
        lambda: store.relabel(3, "push"),
        lambda: store.tag(3, "x"),
        lambda: store.delete(3),
    ):
        with pytest.raises(StoreError, match="deleted"):
            call()
    assert snapshot(store) == before


def test_edits_of_unknown_ids_tags_and_labels_change_nothing(store):
    store.tag(2, "keep")
    before = snapshot(store)
    with pytest.raises(UnknownNameError, match="trajectory id"):
        store.relabel(99, "push")
    with pytest.raises(UnknownNameError, match="contact-motion class"):
        store.relabel(2, "wave")
    with pytest.raises(UnknownNameError, match="keep"):
        store.untag(2, "keep", "missing")
    with pytest.raises(StoreError, match="invalid tag"):
        store.tag(2, "ok", "a,b")
    with pytest.raises(StoreError, match="invalid tag"):
        store.tag(2, " padded")
    with pytest.raises(StoreError, match="at least one"):
        store.tag(2)
    assert snapshot(store) == before
