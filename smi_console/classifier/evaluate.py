"""Validation metrics: the paper's ACC (eq. 11) beside its ceiling, ACC after the action,
last-step ACC, per-class ACC, confusion matrices and reaction time from the action."""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
import torch

from smi_console.classifier.model import ContactLSTM
from smi_console.classifier.sequences import Sequences
from smi_console.errors import ShapeError

Precision = Literal["fp32", "bf16"]


def autocast(device: torch.device, precision: Precision) -> contextlib.AbstractContextManager:
    """bf16 autocast on ``device`` when asked for, else a no-op context."""
    if precision == "bf16":
        return torch.autocast(device.type, dtype=torch.bfloat16)
    return contextlib.nullcontext()


@torch.no_grad()
def predict(
    model: ContactLSTM,
    seqs: Sequences,
    *,
    batch_size: int = 256,
    precision: Precision = "fp32",
    device: torch.device | None = None,
) -> np.ndarray:
    """Class index predicted at every step, ``(N, T)`` int64 (padding steps included)."""
    device = device or next(model.parameters()).device
    was_training = model.training
    model.eval()
    out = np.zeros(seqs.x.shape[:2], dtype=np.int64)
    for s in range(0, seqs.n, batch_size):
        xb = torch.from_numpy(seqs.x[s : s + batch_size]).to(device)
        with autocast(device, precision):
            logits = model(xb, predict=False).logits
        out[s : s + batch_size] = logits.float().argmax(-1).cpu().numpy()
    model.train(was_training)
    return out


def valid_mask(lengths: np.ndarray, steps: int) -> np.ndarray:
    """``(N, steps)`` true inside each trajectory."""
    return np.arange(steps)[None, :] < np.asarray(lengths)[:, None]


def action_starts(
    n: int,
    action_steps: Sequence[int | None] | None = None,
    onsets: Sequence[int | None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The step each trajectory's class becomes knowable, and where it came from.

    Uses ``action_steps[i]`` where known, else ``onsets[i]`` (the target motion's start,
    an earlier, looser bound), else none: then every step of the trajectory counts as
    reachable and it has no reaction time.

    Returns:
        ``(N,)`` int64 start step (0 where unknown) and ``(N,)`` int8 source:
        ``2`` action step, ``1`` onset step (fallback), ``0`` unknown.
    """
    starts = np.zeros(n, dtype=np.int64)
    source = np.zeros(n, dtype=np.int8)
    for code, given in ((1, onsets), (2, action_steps)):  # the action step wins
        if given is None:
            continue
        if len(given) != n:
            raise ShapeError(f"need one start step per trajectory ({n}), got {len(given)}")
        for i, s in enumerate(given):
            if s is not None:
                starts[i], source[i] = int(s), code
    return starts, source


def after_action_mask(lengths: np.ndarray, starts: np.ndarray, steps: int) -> np.ndarray:
    """``(N, steps)`` true at the valid steps at or after each trajectory's action start."""
    return valid_mask(lengths, steps) & (np.arange(steps)[None, :] >= np.asarray(starts)[:, None])


def step_accuracy(
    pred: np.ndarray, y: np.ndarray, lengths: np.ndarray, mask: np.ndarray | None = None
) -> float:
    """Eq. 11: the fraction of all valid steps (or of ``mask``'s) whose prediction is right."""
    mask = valid_mask(lengths, pred.shape[1]) if mask is None else mask
    hits = (pred == np.asarray(y)[:, None]) & mask
    return float(hits.sum() / max(mask.sum(), 1))


def reaction_steps(pred: np.ndarray, label: int, length: int, start: int) -> int | None:
    """Steps from ``start`` (the action step) until the prediction equals ``label`` for good.

    Returns ``None`` if the last valid prediction is wrong (it never settles), and 0 if
    it settled before ``start``.
    """
    p = pred[:length]
    if p[-1] != label:
        return None
    wrong = np.flatnonzero(p != label)
    settle = int(wrong[-1]) + 1 if wrong.size else 0
    return max(settle - int(start), 0)


@dataclass(frozen=True)
class Metrics:
    """Validation metrics of a model, each beside what the data allow.

    The *action start* of a trajectory is its ``action_step`` (where the target motion's
    distinguishing action begins), else its ``onset_step``, else unknown (see
    :func:`action_starts`). Before it no classifier can know the class.

    Attributes:
        acc: eq. 11, over every valid step of every trajectory.
        ceiling: the share of valid steps at or after the action start (unknown starts
            count every step): the best ``acc`` of a classifier that cannot know the
            class before the action (a lucky guess there can add a little).
        acc_after_action: eq. 11 over the valid steps at or after the action start only
            (0 if there are none).
        acc_last: accuracy of the prediction at each trajectory's last step.
        per_class_acc: eq. 11 restricted to each class's trajectories (slug → ACC).
        per_class_ceiling: ``ceiling`` restricted to each class's trajectories.
        confusion: ``[true][predicted]`` counts of valid steps, in class order.
        confusion_last: ``[true][predicted]`` counts of the last-step predictions.
        classes: the class slugs, in output order.
        reaction_median: median reaction time in steps, from the action start until the
            prediction settles on the label for good (0 if it settled before), over the
            trajectories with a known start that settle (``None`` if none).
        reaction_mean: mean of the same.
        reaction_p90: 90th percentile of the same.
        settled: trajectories with a known action start whose prediction settles.
        with_action: trajectories with a known action start (``action_step`` or the
            ``onset_step`` fallback).
        action_from_onset: of those, the ones whose start is the ``onset_step`` fallback.
        n_trajectories: number of evaluated trajectories.
        n_steps: number of evaluated (valid) steps.
        n_steps_after_action: valid steps at or after the action start.
    """

    acc: float
    ceiling: float
    acc_after_action: float
    acc_last: float
    per_class_acc: dict[str, float]
    per_class_ceiling: dict[str, float]
    confusion: list[list[int]]
    confusion_last: list[list[int]]
    classes: list[str]
    reaction_median: float | None
    reaction_mean: float | None
    reaction_p90: float | None
    settled: int
    with_action: int
    action_from_onset: int
    n_trajectories: int
    n_steps: int
    n_steps_after_action: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return asdict(self)

    def summary(self) -> dict[str, Any]:
        """The scalar and per-class metrics (no confusion matrices)."""
        d = self.to_dict()
        for key in ("confusion", "confusion_last", "classes"):
            d.pop(key)
        return d


def _confusion(true: np.ndarray, pred: np.ndarray, n_cls: int) -> list[list[int]]:
    conf = np.zeros((n_cls, n_cls), dtype=np.int64)
    np.add.at(conf, (true, pred), 1)
    return conf.tolist()


def compute_metrics(
    pred: np.ndarray,
    seqs: Sequences,
    classes: Sequence[str],
    action_steps: Sequence[int | None] | None = None,
    *,
    onsets: Sequence[int | None] | None = None,
) -> Metrics:
    """All metrics from the per-step predictions ``pred`` ``(N, T)``.

    Args:
        pred: predicted class index at every step.
        seqs: the evaluated trajectories (labels and lengths).
        classes: class slugs, in output order.
        action_steps: each trajectory's ``action_step`` (``None`` where unknown).
        onsets: each trajectory's ``onset_step``, the fallback where the action step is
            unknown.
    """
    y, lengths = seqs.y, seqs.lengths
    n, steps = pred.shape
    mask = valid_mask(lengths, steps)
    starts, source = action_starts(n, action_steps, onsets)
    reach = after_action_mask(lengths, starts, steps)
    per_class, per_class_ceiling = {}, {}
    for c, slug in enumerate(classes):
        rows = y == c
        if rows.any():
            per_class[slug] = step_accuracy(pred[rows], y[rows], lengths[rows])
            per_class_ceiling[slug] = float(reach[rows].sum() / max(mask[rows].sum(), 1))
    last_pred = pred[np.arange(n), lengths - 1]
    reactions = [
        r
        for i in np.flatnonzero(source > 0)
        if (r := reaction_steps(pred[i], int(y[i]), int(lengths[i]), int(starts[i]))) is not None
    ]
    arr = np.asarray(reactions, dtype=float)
    return Metrics(
        acc=step_accuracy(pred, y, lengths),
        ceiling=float(reach.sum() / max(mask.sum(), 1)),
        acc_after_action=step_accuracy(pred, y, lengths, reach),
        acc_last=float((last_pred == y).mean()),
        per_class_acc=per_class,
        per_class_ceiling=per_class_ceiling,
        confusion=_confusion(
            np.broadcast_to(y[:, None], pred.shape)[mask], pred[mask], len(classes)
        ),
        confusion_last=_confusion(y, last_pred, len(classes)),
        classes=list(classes),
        reaction_median=float(np.median(arr)) if arr.size else None,
        reaction_mean=float(arr.mean()) if arr.size else None,
        reaction_p90=float(np.percentile(arr, 90)) if arr.size else None,
        settled=len(reactions),
        with_action=int((source > 0).sum()),
        action_from_onset=int((source == 1).sum()),
        n_trajectories=int(n),
        n_steps=int(mask.sum()),
        n_steps_after_action=int(reach.sum()),
    )


def evaluate_model(
    model: ContactLSTM,
    seqs: Sequences,
    classes: Sequence[str],
    action_steps: Sequence[int | None] | None = None,
    *,
    onsets: Sequence[int | None] | None = None,
    precision: Precision = "fp32",
) -> Metrics:
    """Predict every step of ``seqs`` (already column-selected) and compute :class:`Metrics`."""
    pred = predict(model, seqs, precision=precision)
    return compute_metrics(pred, seqs, classes, action_steps, onsets=onsets)
