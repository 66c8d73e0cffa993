"""Glue between the dataset store and the classifier: split arrays in, reports out."""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from smi_console.classifier.evaluate import Metrics
from smi_console.classifier.plots import confusion_png
from smi_console.data.records import TrajectoryRecord
from smi_console.data.split import Split, stratified_split
from smi_console.data.store import Store
from smi_console.data.trained import signal_key
from smi_console.errors import TrainingError


@dataclass(frozen=True)
class SplitArrays:
    """A store's trajectories as arrays, training ones first, then validation ones.

    Attributes:
        x: ``(N, T, 301)`` frames.
        y: ``(N,)`` label indices into ``classes``.
        ids: store id of each row.
        val_idx: rows that are validation trajectories.
        onsets: ``meta.onset_step`` of each row (``None`` if unknown).
        action_steps: ``meta.action_step`` of each row (``None`` if unknown). Pass both
            to :func:`~smi_console.classifier.evaluate.compute_metrics`: it falls back on
            the onset where the action step is unknown.
        operators: ``meta.operator`` of each row.
        classes: the label order of ``y``.
        data_hash: the store's content hash of these ids.
        sides: the patch of each row.
        signals: ``signal_sha256`` of each row (its content; ``classifier.replay``).
    """

    x: np.ndarray
    y: np.ndarray
    ids: list[int]
    val_idx: np.ndarray
    onsets: list[int | None]
    action_steps: list[int | None]
    operators: list[str]
    classes: tuple[str, ...]
    data_hash: str
    sides: list[str] = field(default_factory=list)
    signals: list[str] = field(default_factory=list)

    def val_mask(self) -> np.ndarray:
        """``(N,)`` True on the validation rows."""
        mask = np.zeros(len(self.y), dtype=bool)
        mask[self.val_idx] = True
        return mask

    def subset(self, rows: np.ndarray) -> SplitArrays:
        """These rows only (in the given order); ``val_idx`` follows them."""
        rows = np.asarray(rows, dtype=np.int64)
        is_val = self.val_mask()
        pick = rows.tolist()
        return replace(
            self,
            x=self.x[rows],
            y=self.y[rows],
            ids=[self.ids[i] for i in pick],
            val_idx=np.flatnonzero(is_val[rows]),
            onsets=[self.onsets[i] for i in pick],
            action_steps=[self.action_steps[i] for i in pick],
            operators=[self.operators[i] for i in pick],
            sides=[self.sides[i] for i in pick],
            signals=[self.signals[i] for i in pick] if self.signals else [],
        )


def load_split(
    store: Store,
    classes: Sequence[str],
    *,
    seed: int = 0,
    val_fraction: float = 0.2,
    part: str = "all",
    select_train: Callable[[list[TrajectoryRecord]], Sequence[int]] | None = None,
    roles: tuple[frozenset[str], frozenset[str]] | None = None,
) -> SplitArrays:
    """Read the store's trajectories of ``classes`` with the stratified seeded split.

    Args:
        store: an open store.
        classes: the class slugs to train on (their order is the output order).
        seed: the split's seed.
        val_fraction: share of each class held out.
        part: ``all`` (train then val rows), or only ``val`` / ``train``.
        select_train: given the training trajectories' records, the ids of those to load
            (a quick update's new and replayed ones, :func:`~.replay.plan_replay`); the
            validation part stays the whole split's.
        roles: a warm start's base model's ``(trained, validated)`` content keys
            (:func:`~smi_console.data.trained.read_trained`): a trajectory it trained on
            stays a training one and one it validated on a validation one, whatever the
            grown store's split says. The others (new since it) take a role from their
            own content and the seed (:func:`content_role`), which does not change as the
            store grows or with which retrain sees them first. So neither model is
            validated on what it trained on, and the two are compared on the same unseen
            trajectories.
    """
    classes = tuple(classes)
    records = [r for r in store.records() if r.label in classes]
    if not records:
        raise TrainingError(
            f"the store {store.path} has no trajectories "
            f"of the classes {', '.join(classes)}: generate or record some first"
        )
    split = stratified_split(records, val_fraction=val_fraction, seed=seed)
    if roles is not None:
        split = _keep_roles(records, roles, seed=seed, val_fraction=val_fraction)
    if select_train is not None:
        in_train = set(split.train)
        chosen = set(select_train([r for r in records if r.id in in_train]))
        split = split._replace(train=sorted(i for i in split.train if i in chosen))
    ids = {"all": split.train + split.val, "val": split.val, "train": split.train}[part]
    if not ids:
        raise TrainingError(f"the {part} split is empty ({len(records)} trajectories in all)")
    arrays = store.arrays(ids, classes=classes)
    n_val = len(split.val) if part == "all" else (len(ids) if part == "val" else 0)
    val_idx = np.arange(len(ids) - n_val, len(ids), dtype=np.int64)
    return SplitArrays(
        x=arrays.X,
        y=arrays.y,
        ids=[r.id for r in arrays.records],
        val_idx=val_idx,
        onsets=[r.meta.onset_step for r in arrays.records],
        action_steps=[r.meta.action_step for r in arrays.records],
        operators=[r.meta.operator for r in arrays.records],
        classes=classes,
        data_hash=store.data_hash(ids),
        sides=[r.side for r in arrays.records],
        signals=[r.signal_sha256 for r in arrays.records],
    )


def content_role(key: str, *, seed: int, val_fraction: float) -> bool:
    """Whether a trajectory with content key ``key`` validates (else trains): a seeded
    hash of its content below ``val_fraction``, the same in any store."""
    digest = hashlib.sha256(f"smi-role:{seed}:{key}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2**64 < val_fraction


def _keep_roles(
    records: Sequence[TrajectoryRecord],
    roles: tuple[frozenset[str], frozenset[str]],
    *,
    seed: int,
    val_fraction: float,
) -> Split:
    trained, validated = roles
    train: list[int] = []
    val: list[int] = []
    for r in records:
        key = signal_key(r.signal_sha256)
        if key in validated:
            to_val = True
        elif key in trained:
            to_val = False
        else:
            to_val = content_role(key, seed=seed, val_fraction=val_fraction)
        (val if to_val else train).append(r.id)
    return Split(sorted(train), sorted(val))


def write_evaluation(out_dir: str | Path, metrics: Metrics) -> dict[str, Path]:
    """Write the evaluation files into ``out_dir``.

    ``metrics.json`` (:meth:`Metrics.summary`), ``confusion.json`` / ``confusion.png``
    (every valid step) and ``confusion_last.json`` / ``confusion_last.png`` (each
    trajectory's last step).
    """
    from smi_console.classifier.checkpoint import write_json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {
        "metrics": out / "metrics.json",
        "confusion_json": out / "confusion.json",
        "confusion_png": out / "confusion.png",
        "confusion_last_json": out / "confusion_last.json",
        "confusion_last_png": out / "confusion_last.png",
    }
    write_json(paths["metrics"], metrics.summary())
    for name, counts, steps in (
        ("confusion", metrics.confusion, "every valid step"),
        ("confusion_last", metrics.confusion_last, "the last step of each trajectory"),
    ):
        write_json(
            paths[f"{name}_json"],
            {
                "classes": metrics.classes,
                "rows": "true",
                "columns": "predicted",
                "steps": steps,
                "counts": counts,
            },
        )
        confusion_png(counts, metrics.classes, paths[f"{name}_png"])
    return paths
