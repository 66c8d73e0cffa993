"""Train/validation split by trajectory, stratified by label, seeded and deterministic."""

from __future__ import annotations

from collections.abc import Iterable
from typing import NamedTuple

import numpy as np

from smi_console.classes import CLASS_SLUGS, class_index
from smi_console.data.records import TrajectoryRecord
from smi_console.errors import ConfigError


class Split(NamedTuple):
    """Trajectory ids of the two parts, each sorted ascending."""

    train: list[int]
    val: list[int]


def stratified_split(
    records: Iterable[TrajectoryRecord], *, val_fraction: float = 0.2, seed: int = 0
) -> Split:
    """Split trajectories into train and validation ids, class by class.

    Each class sends ``round(n * val_fraction)`` of its ``n`` trajectories to validation,
    but at least one (when ``n >= 2``) and never all of them. Which ones is drawn from a
    generator seeded by ``(seed, class index)`` over the class's sorted ids, so the split
    depends only on the seed and the ids of that class: adding data to one class leaves
    the others' splits unchanged.

    Args:
        records: the trajectories to split (e.g. ``store.records()``).
        val_fraction: share of each class held out, in (0, 1).
        seed: any non-negative integer.
    """
    if not 0.0 < val_fraction < 1.0:
        raise ConfigError(f"val_fraction must lie in (0, 1), got {val_fraction}")
    if seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, got {seed}")
    by_label: dict[str, list[int]] = {}
    for r in records:
        by_label.setdefault(r.label, []).append(r.id)
    train: list[int] = []
    val: list[int] = []
    for label in sorted(by_label, key=lambda s: class_index(s, CLASS_SLUGS)):
        ids = np.sort(np.asarray(by_label[label], dtype=np.int64))
        if len(np.unique(ids)) != len(ids):
            raise ConfigError(f"duplicate trajectory ids in class {label!r}")
        n_val = _n_val(len(ids), val_fraction)
        rng = np.random.default_rng(np.random.SeedSequence([seed, class_index(label)]))
        chosen = rng.permutation(len(ids))[:n_val]
        mask = np.zeros(len(ids), bool)
        mask[chosen] = True
        val.extend(ids[mask].tolist())
        train.extend(ids[~mask].tolist())
    return Split(sorted(train), sorted(val))


def _n_val(n: int, fraction: float) -> int:
    if n < 2:
        return 0
    return int(min(max(round(n * fraction), 1), n - 1))
