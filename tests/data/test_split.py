from __future__ import annotations

from collections import Counter

import pytest

from smi_console.classes import CLASS_SLUGS
from smi_console.data import TrajectoryMeta, TrajectoryRecord, stratified_split
from smi_console.errors import ConfigError


def _records(per_class: dict[str, int], start: int = 1) -> list[TrajectoryRecord]:
    out, tid = [], start
    for label, n in per_class.items():
        for _ in range(n):
            out.append(TrajectoryRecord(tid, TrajectoryMeta(label=label, side="right")))
            tid += 1
    return out


PAPER_LIKE = dict.fromkeys(CLASS_SLUGS, 61)  # 17 x 61 = 1037 trajectories


def test_split_is_eighty_twenty_within_every_class():
    recs = _records(PAPER_LIKE)
    train, val = stratified_split(recs, seed=3)
    label = {r.id: r.label for r in recs}
    assert sorted(train + val) == [r.id for r in recs] and not set(train) & set(val)
    per_class = Counter(label[i] for i in val)
    assert set(per_class.values()) == {12}  # round(61 * 0.2)
    assert abs(len(val) / len(recs) - 0.2) < 0.01


def test_same_seed_same_split_other_seed_other_split():
    recs = _records(PAPER_LIKE)
    assert stratified_split(recs, seed=7) == stratified_split(list(reversed(recs)), seed=7)
    assert stratified_split(recs, seed=7).val != stratified_split(recs, seed=8).val


def test_adding_data_to_one_class_leaves_the_others_split_unchanged():
    base = {"push": 20, "pull": 20}
    a = stratified_split(_records(base), seed=1)
    grown = _records(base) + _records({"no-touch": 9}, start=100)
    b = stratified_split(grown, seed=1)
    assert set(a.val) <= set(b.val) and set(b.val) - set(a.val) <= set(range(100, 109))


def test_tiny_classes_keep_at_least_one_trajectory_on_each_side():
    train, val = stratified_split(_records({"push": 1, "pull": 2, "no-touch": 3}), seed=0)
    assert 1 in train  # a lone trajectory trains
    assert len({2, 3} & set(val)) == 1 and len({4, 5, 6} & set(val)) == 1


@pytest.mark.parametrize("fraction", [0.0, 1.0, -0.1, 1.5])
def test_val_fraction_outside_zero_one_is_refused(fraction):
    with pytest.raises(ConfigError, match=r"\(0, 1\)"):
        stratified_split(_records({"push": 5}), val_fraction=fraction)


def test_split_works_on_store_records(store):
    train, val = stratified_split(store.records(), seed=0)
    assert train == list(range(1, 13)) and val == []  # one trajectory per class: all train
    for tid in (1, 2, 3):
        store.relabel(tid, "push")
    train, val = stratified_split(store.records(), seed=0)
    assert len(val) == 1 and val[0] in (1, 2, 3) and len(train) == 11
