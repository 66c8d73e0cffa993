"""Quick updates: a warm start trained on what is new since a model, with a replay of what
it already knew (issue 18's fast retrain).

A model folder's ``trained.json`` (:mod:`smi_console.data.trained`) names, by content,
the trajectories it trained and validated on. A quick update (:func:`plan_replay`) trains on every training trajectory whose key the
base model does not know, plus ``replay`` of those it knows, drawn class by class in
proportion and seeded, so that the update learns the new recordings without forgetting
the rest (experience replay). Its cost is set by ``len(new) + replay``, not by the size
of the store.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smi_console.data.records import TrajectoryRecord
from smi_console.data.trained import signal_key


@dataclass(frozen=True)
class ReplayPlan:
    """Which training trajectories a quick update uses.

    Attributes:
        new: store ids of the training trajectories the base model did not know.
        replayed: store ids of the known ones drawn for replay (with ``each_epoch``:
            every known one, the pool each epoch draws from).
        known: how many known training trajectories there were to draw from.
        each_epoch: ``None``: one draw for the whole update; else each epoch trains on
            the new ones and a fresh draw of this many known ones (:func:`epoch_draw`).
    """

    new: tuple[int, ...]
    replayed: tuple[int, ...]
    known: int
    each_epoch: int | None = None

    def counts(self) -> dict[str, int | bool]:
        """How many were new, replayed and known (a model's ``metrics.replay``); with a
        draw each epoch, ``replayed`` is the draw's size and ``pool`` what it draws from."""
        if self.each_epoch is None:
            return {"new": len(self.new), "replayed": len(self.replayed), "known": self.known}
        return {
            "new": len(self.new),
            "replayed": min(self.each_epoch, len(self.replayed)),
            "known": self.known,
            "pool": len(self.replayed),
            "each_epoch": True,
        }

    @property
    def ids(self) -> tuple[int, ...]:
        """Every trajectory the update trains on, ascending."""
        return tuple(sorted(self.new + self.replayed))


def plan_replay(
    train: Sequence[TrajectoryRecord],
    known: frozenset[str],
    replay: int,
    *,
    seed: int = 0,
    each_epoch: bool = False,
) -> ReplayPlan:
    """Split ``train`` into new and known trajectories and draw ``replay`` known ones
    (``each_epoch``: keep every known one as the pool of a fresh draw each epoch).

    The draw is stratified by label (each class gives its share of ``replay``, rounded,
    at least one where it has any) and seeded, so the same store, model and seed give the
    same plan.
    """
    if replay < 0:
        raise ValueError(f"replay must be >= 0, got {replay}")
    new = [r.id for r in train if signal_key(r.signal_sha256) not in known]
    old = sorted((r for r in train if signal_key(r.signal_sha256) in known), key=lambda r: r.id)
    if not old or replay == 0:
        return ReplayPlan(tuple(new), (), len(old))
    if each_epoch:
        return ReplayPlan(tuple(new), tuple(sorted(r.id for r in old)), len(old), replay)
    ids = np.asarray([r.id for r in old], dtype=np.int64)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 18]))
    picked = ids[stratified_draw([r.label for r in old], replay, rng)]
    return ReplayPlan(tuple(new), tuple(sorted(picked.tolist())), len(old))


def stratified_draw(labels: Sequence[str], n: int, rng: np.random.Generator) -> np.ndarray:
    """Positions of about ``n`` of ``labels``' items, drawn without replacement, each
    label giving its share (rounded, at least one), labels in sorted order; ascending."""
    share = min(1.0, n / len(labels))
    by_label: dict[str, list[int]] = {}
    for i, label in enumerate(labels):
        by_label.setdefault(label, []).append(i)
    picked: list[int] = []
    for label in sorted(by_label):
        pos = np.asarray(by_label[label], dtype=np.int64)
        k = min(len(pos), max(1, round(share * len(pos))))
        picked.extend(rng.choice(pos, size=k, replace=False).tolist())
    return np.sort(np.asarray(picked, dtype=np.int64))


def epoch_draw(labels: Sequence[str], n: int, *, seed: int, epoch: int) -> np.ndarray:
    """Positions in the pool (its items' ``labels``) that epoch ``epoch`` replays: a
    stratified draw of ``n``, seeded by the update's seed and the epoch."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 18, epoch]))
    return stratified_draw(labels, n, rng)
