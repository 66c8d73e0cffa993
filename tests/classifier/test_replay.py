"""Quick updates: which trajectories a warm start trains on, and the record of what a model
knew (classifier/replay.py, the pipeline's ``replay``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from smi_console.classes import CLASS_SLUGS
from smi_console.classifier.model import ModelConfig
from smi_console.classifier.pipeline import TrainRequest, train_model
from smi_console.classifier.replay import plan_replay
from smi_console.classifier.train import TrainConfig
from smi_console.data.meta import TrajectoryMeta
from smi_console.data.records import TrajectoryRecord
from smi_console.data.store import Store
from smi_console.data.trained import TRAINED_FILE, read_trained, signal_key
from tests.server.conftest import learnable_trajectories

TINY = ModelConfig(encoder=(8,), hidden=8, classifier=(8,), predictor=(8,))


def _record(i: int, label: str) -> TrajectoryRecord:
    return TrajectoryRecord(
        i, TrajectoryMeta(label=label, side="right"), signal_sha256=f"{i:016x}" + "0" * 48
    )


def test_plan_replay_splits_new_from_known_and_draws_per_class() -> None:
    train = [_record(i, "push" if i % 2 else "pull") for i in range(1, 41)]
    known = frozenset(signal_key(r.signal_sha256) for r in train[:30])
    plan = plan_replay(train, known, 10, seed=3)
    assert plan.new == tuple(range(31, 41))
    assert plan.known == 30
    assert len(plan.replayed) == 10 and set(plan.replayed) <= set(range(1, 31))
    labels = [train[i - 1].label for i in plan.replayed]
    assert labels.count("push") == labels.count("pull") == 5  # stratified
    assert plan_replay(train, known, 10, seed=3) == plan  # seeded
    assert plan_replay(train, known, 10, seed=4).replayed != plan.replayed
    assert plan.ids == tuple(sorted(plan.new + plan.replayed))
    assert plan_replay(train, known, 0).replayed == ()
    assert len(plan_replay(train, known, 1000).replayed) == 30  # never more than known
    with pytest.raises(ValueError, match="replay"):
        plan_replay(train, known, -1)


def _store(path: Path, per_class: int, seed: int) -> Store:
    store = Store.create(path)
    store.append_many(learnable_trajectories(CLASS_SLUGS, per_class, seed=seed))
    return store


def test_quick_update_trains_on_new_plus_replay_and_compares_on_the_same_split(
    tmp_path: Path,
) -> None:
    with _store(tmp_path / "data", 4, seed=0) as store:
        first_ids = [r.id for r in store.records()]
    cfg = TrainConfig(epochs=1, batch_size=16, progress=False, threads=1)
    base = train_model(
        TrainRequest(data=tmp_path / "data", config=cfg, out=tmp_path / "base", model=TINY)
    )
    known = read_trained(tmp_path / "base")
    with Store.open(tmp_path / "data", readonly=True) as store:
        keys = {r.id: signal_key(r.signal_sha256) for r in store.records()}
    assert known == set(keys.values())  # train and validation trajectories, by content
    assert json.loads((tmp_path / "base" / TRAINED_FILE).read_text())["val"] == sorted(
        keys[i] for i in base.val_ids
    )
    with Store.open(tmp_path / "data") as store:  # a later round's recordings
        store.append_many(learnable_trajectories(CLASS_SLUGS[:3], 3, seed=1))
        new_ids = sorted(set(r.id for r in store.records()) - set(first_ids))
    update = train_model(
        TrainRequest(
            data=tmp_path / "data",
            config=cfg,
            out=tmp_path / "update",
            init=tmp_path / "base",
            replay=5,
        )
    )
    plan = update.replay
    assert plan is not None
    val = set(update.val_ids)
    assert set(plan.new) == set(new_ids) - val  # every new training trajectory, no other
    assert len(plan.replayed) >= 5 and set(plan.replayed) <= set(first_ids)
    assert len(update.result.train_idx) == len(plan.new) + len(plan.replayed)
    c = update.comparison
    assert c is not None and update.metrics is not None
    assert c.base.n_trajectories == update.metrics.n_trajectories == len(val)
    # a warm start keeps its base's roles: what the base validated on is validated on
    with Store.open(tmp_path / "data", readonly=True) as store:
        keys = {r.id: signal_key(r.signal_sha256) for r in store.records()}
    base_val = {keys[i] for i in base.val_ids}
    assert base_val <= {keys[i] for i in val}
    assert not (read_trained(tmp_path / "base", "train") & {keys[i] for i in val})
    fresh = [i for i in val if keys[i] not in known]
    assert c.known is not None and c.known[0].n_trajectories == len(val) - len(fresh)
    if fresh:
        assert c.fresh is not None and c.fresh[1].n_trajectories == len(fresh)
        gain = c.fresh[1].acc_after_action - c.fresh[0].acc_after_action
        learns = gain > 0 or (gain == 0 and update.metrics.acc > c.base.acc)
        keeps = c.known[1].acc >= c.known[0].acc - 0.01
        assert c.better == (learns and keeps)
    model_json = json.loads((tmp_path / "update" / "model.json").read_text())
    assert model_json["metrics"]["replay"] == {
        "new": len(plan.new),
        "replayed": len(plan.replayed),
        "known": plan.known,
    }
    assert read_trained(tmp_path / "update") >= known  # it knows what its base knew
    # in the roles it knew them: the base's validation trajectories stay validation ones
    up_train, up_val = (read_trained(tmp_path / "update", p) for p in ("train", "val"))
    assert not up_train & up_val
    assert read_trained(tmp_path / "base", "val") <= up_val
    assert read_trained(tmp_path / "base", "train") <= up_train
    full = train_model(
        TrainRequest(data=tmp_path / "data", config=cfg, init=tmp_path / "base", replay=None)
    )
    assert full.replay is None
    assert len(full.result.train_idx) == len(first_ids) + len(new_ids) - len(full.val_ids)
    assert np.isfinite(full.metrics.acc)
    _a_second_update_counts_every_recording_since_the_first_model(
        tmp_path, cfg, known, {keys[i] for i in fresh}
    )


def _a_second_update_counts_every_recording_since_the_first_model(
    tmp_path: Path, cfg: TrainConfig, known: frozenset[str], fresh: set[str]
) -> None:
    """The lineage's origin: the next update counts the last round's validation
    recordings as new too (recorded since the first model), not only its own round's."""
    assert read_trained(tmp_path / "update", "origin") == known
    assert read_trained(tmp_path / "base", "origin") == known  # a first model is its own
    with Store.open(tmp_path / "data") as store:
        store.append_many(learnable_trajectories(CLASS_SLUGS[:3], 3, seed=2))
    second = train_model(
        TrainRequest(
            data=tmp_path / "data", config=cfg, out=tmp_path / "second",
            init=tmp_path / "update", replay=5,
        )
    )  # fmt: skip
    with Store.open(tmp_path / "data", readonly=True) as store:
        keys = {r.id: signal_key(r.signal_sha256) for r in store.records()}
    since_first = {keys[i] for i in second.val_ids if keys[i] not in known}
    assert fresh <= since_first and len(since_first) > len(fresh)
    assert second.comparison is not None and second.comparison.fresh is not None
    assert second.comparison.fresh[0].n_trajectories == len(since_first)
    assert read_trained(tmp_path / "second", "origin") == known


def test_a_new_trajectorys_role_follows_its_content_and_the_seed() -> None:
    from smi_console.classifier.store_io import content_role

    keys = [f"{k:016x}" for k in range(4000)]
    roles = [content_role(k, seed=0, val_fraction=0.2) for k in keys]
    assert 0.18 < sum(roles) / len(roles) < 0.22
    assert roles == [content_role(k, seed=0, val_fraction=0.2) for k in keys]  # stable
    assert roles != [content_role(k, seed=1, val_fraction=0.2) for k in keys]


def test_a_replay_drawn_each_epoch_keeps_the_new_and_draws_the_known_afresh(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from smi_console.classifier import trainer
    from smi_console.classifier.replay import epoch_draw

    labels = ["push"] * 20 + ["pull"] * 10
    a, b = epoch_draw(labels, 9, seed=0, epoch=1), epoch_draw(labels, 9, seed=0, epoch=2)
    assert len(a) == 9 and [labels[i] for i in a].count("push") == 6  # stratified
    assert np.array_equal(a, epoch_draw(labels, 9, seed=0, epoch=1)) and not np.array_equal(a, b)

    with _store(tmp_path / "data", 4, seed=0) as store:
        first_ids = {r.id for r in store.records()}
    cfg = TrainConfig(epochs=1, batch_size=16, progress=False, threads=1)
    train_model(TrainRequest(data=tmp_path / "data", config=cfg, out=tmp_path / "base", model=TINY))
    with Store.open(tmp_path / "data") as store:
        store.append_many(learnable_trajectories(CLASS_SLUGS[:3], 3, seed=1))
    seen: list[np.ndarray] = []
    real = trainer.run_epoch

    def spy(*args, rows=None, **kw):  # noqa: ANN002, ANN003, ANN202
        seen.append(rows)
        return real(*args, rows=rows, **kw)

    monkeypatch.setattr(trainer, "run_epoch", spy)
    request = TrainRequest(
        data=tmp_path / "data",
        config=TrainConfig(epochs=3, batch_size=16, progress=False, threads=1),
        init=tmp_path / "base",
        replay=8,
        replay_each_epoch=True,
    )
    update = train_model(request)
    plan = update.replay
    assert plan is not None and plan.each_epoch == 8
    assert set(plan.replayed) == set(first_ids) - set(update.val_ids)  # the whole pool
    assert plan.counts()["replayed"] == 8 and plan.counts()["pool"] == len(plan.replayed)
    ids = np.asarray(plan.ids)  # the training rows, in the order they were loaded
    train_ids = [set(ids[pos].tolist()) for pos in seen]
    assert len(seen) == 3
    for epoch in train_ids:
        assert set(plan.new) <= epoch and 8 <= len(epoch - set(plan.new)) <= 8 + 17
    assert train_ids[0] != train_ids[1]
    with pytest.raises(Exception, match="subset of the training rows"):
        trainer._positions(np.array([0, 2, 4]), np.array([2, 3]))
