"""A warm start's new model beside its base model, on the same validation trajectories,
and the verdict the console's *Activate* follows.

The validation trajectories fall in two parts: the **known** ones, which the lineage's
first model knew (the operators and motions it was built on: does the new model
forget?), and the **new** ones, recorded since (the operator or motions being brought
in: does the new model learn them?). Neither model trained on either part (a warm start
keeps its base's roles, :func:`~.store_io.load_split`), and the new part grows with
every round (``trained.json``'s origin, :mod:`smi_console.data.trained`) instead of
restarting at the few recordings since the last retrain.

The verdict: **better** when the new model reads the new trajectories better (ACC after
the action, the classifier's own share; on a tie, when its eq. 11 over all validation
trajectories is higher) and loses at most :data:`FORGET_TOLERANCE` of eq. 11 on the
known ones; without new validation trajectories, when its eq. 11 over all of them is
higher. On the pooled validation split alone a new operator's few recordings weigh
nothing beside the known operators' hundreds, so a model that learned them would never
be activated (docs/results/iterative-loop.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from smi_console.classifier.evaluate import Metrics

FORGET_TOLERANCE = 0.01  # eq. 11 on the known validation trajectories (issue 18: 1 point)
RULE = (
    "the recordings since the first model read better (ACC after the action; on a tie, a "
    "higher eq. 11 overall) and at most 1 point of eq. 11 lost on the known trajectories; "
    "without new ones, a higher eq. 11"
)  # the verdict in words, as the Train tab shows it


@dataclass(frozen=True)
class Comparison:
    """The new model and its base on the same validation trajectories.

    Attributes:
        base: the base model on every validation trajectory.
        known: ``(base, new)`` on those the lineage's first model knew (``None``: none).
        fresh: ``(base, new)`` on those recorded since the lineage's first model
            (``None``: none).
        better: the verdict (the module's rule).
    """

    base: Metrics
    known: tuple[Metrics, Metrics] | None
    fresh: tuple[Metrics, Metrics] | None
    better: bool


def compare(
    new_all: Metrics,
    evaluate: Callable[[str, np.ndarray], Metrics],
    val_rows: np.ndarray,
    is_new: np.ndarray,
) -> Comparison:
    """Compare on ``val_rows``; ``evaluate(which, rows)`` gives ``which`` ("base" or
    "new") model's metrics on those rows, ``is_new`` marks the rows recorded since the
    lineage's first model."""
    base = evaluate("base", val_rows)
    fresh_rows, known_rows = val_rows[is_new], val_rows[~is_new]
    known = fresh = None
    if known_rows.size:
        known = (evaluate("base", known_rows), evaluate("new", known_rows))
    if fresh_rows.size:
        fresh = (evaluate("base", fresh_rows), evaluate("new", fresh_rows))
    if fresh is None:
        better = new_all.acc > base.acc
    else:
        gain = fresh[1].acc_after_action - fresh[0].acc_after_action
        learns = gain > 0 or (gain == 0 and new_all.acc > base.acc)
        keeps = known is None or known[1].acc >= known[0].acc - FORGET_TOLERANCE
        better = bool(learns and keeps)
    return Comparison(base, known, fresh, bool(better))
