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
        replayed: store ids of the known ones drawn for replay.
        known: how many known training trajectories there were to draw from.
    """

    new: tuple[int, ...]
    replayed: tuple[int, ...]
    known: int

    def counts(self) -> dict[str, int]:
        """How many were new, replayed and known (a model's ``metrics.replay``)."""
        return {"new": len(self.new), "replayed": len(self.replayed), "known": self.known}

    @property
    def ids(self) -> tuple[int, ...]:
        """Every trajectory the update trains on, ascending."""
        return tuple(sorted(self.new + self.replayed))


def plan_replay(
    train: Sequence[TrajectoryRecord], known: frozenset[str], replay: int, *, seed: int = 0
) -> ReplayPlan:
    """Split ``train`` into new and known trajectories and draw ``replay`` known ones.

    The draw is stratified by label (each class gives its share of ``replay``, rounded,
    at least one where it has any) and seeded, so the same store, model and seed give the
    same plan.
    """
    if replay < 0:
        raise ValueError(f"replay must be >= 0, got {replay}")
    new = [r.id for r in train if signal_key(r.signal_sha256) not in known]
    old = [r for r in train if signal_key(r.signal_sha256) in known]
    if not old or replay == 0:
        return ReplayPlan(tuple(new), (), len(old))
    share = min(1.0, replay / len(old))
    by_label: dict[str, list[int]] = {}
    for r in old:
        by_label.setdefault(r.label, []).append(r.id)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 18]))
    picked: list[int] = []
    for label in sorted(by_label):
        ids = np.sort(np.asarray(by_label[label], dtype=np.int64))
        n = min(len(ids), max(1, round(share * len(ids))))
        picked.extend(rng.choice(ids, size=n, replace=False).tolist())
    return ReplayPlan(tuple(new), tuple(sorted(picked)), len(old))
