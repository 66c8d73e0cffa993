"""Validation metrics: the paper's ACC (eq. 11), per-class ACC, confusion, reaction time."""

from __future__ import annotations

import contextlib
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any, Literal

import numpy as np
import torch

from smi_console.classifier.model import ContactLSTM
from smi_console.classifier.sequences import Sequences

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


def step_accuracy(pred: np.ndarray, y: np.ndarray, lengths: np.ndarray) -> float:
    """Eq. 11: the fraction of all valid steps whose prediction equals the label."""
    mask = valid_mask(lengths, pred.shape[1])
    hits = (pred == np.asarray(y)[:, None]) & mask
    return float(hits.sum() / max(mask.sum(), 1))


def reaction_steps(pred: np.ndarray, label: int, length: int, onset: int) -> int | None:
    """Steps from ``onset`` until the prediction equals ``label`` for good.

    Returns ``None`` if the last valid prediction is wrong (it never settles).
    """
    p = pred[:length]
    if p[-1] != label:
        return None
    wrong = np.flatnonzero(p != label)
    settle = int(wrong[-1]) + 1 if wrong.size else 0
    return max(settle - int(onset), 0)


@dataclass(frozen=True)
class Metrics:
    """Validation metrics of a model.

    Attributes:
        acc: eq. 11, over every valid step of every trajectory.
        acc_last: accuracy of the prediction at each trajectory's last step.
        per_class_acc: eq. 11 restricted to each class's trajectories (slug → ACC).
        confusion: ``[true][predicted]`` counts of valid steps, in class order.
        classes: the class slugs, in output order.
        reaction_median: median reaction time in steps over trajectories with an onset
            that settle (``None`` if none).
        reaction_mean: mean of the same.
        reaction_p90: 90th percentile of the same.
        settled: trajectories with a known onset whose prediction settles on the label.
        with_onset: trajectories with a known onset.
        n_trajectories: number of evaluated trajectories.
        n_steps: number of evaluated steps.
    """

    acc: float
    acc_last: float
    per_class_acc: dict[str, float]
    confusion: list[list[int]]
    classes: list[str]
    reaction_median: float | None
    reaction_mean: float | None
    reaction_p90: float | None
    settled: int
    with_onset: int
    n_trajectories: int
    n_steps: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return asdict(self)

    def summary(self) -> dict[str, Any]:
        """The scalar metrics (no confusion matrix)."""
        d = self.to_dict()
        d.pop("confusion")
        d.pop("classes")
        return d


def compute_metrics(
    pred: np.ndarray,
    seqs: Sequences,
    classes: Sequence[str],
    onsets: Sequence[int | None] | None = None,
) -> Metrics:
    """All metrics from the per-step predictions ``pred`` ``(N, T)``."""
    y, lengths = seqs.y, seqs.lengths
    n_cls = len(classes)
    mask = valid_mask(lengths, pred.shape[1])
    conf = np.zeros((n_cls, n_cls), dtype=np.int64)
    np.add.at(conf, (np.broadcast_to(y[:, None], pred.shape)[mask], pred[mask]), 1)
    per_class = {}
    for c, slug in enumerate(classes):
        rows = y == c
        if rows.any():
            per_class[slug] = step_accuracy(pred[rows], y[rows], lengths[rows])
    last = pred[np.arange(len(y)), lengths - 1] == y
    reactions: list[int] = []
    with_onset = 0
    for i, onset in enumerate(onsets or [None] * len(y)):
        if onset is None:
            continue
        with_onset += 1
        r = reaction_steps(pred[i], int(y[i]), int(lengths[i]), int(onset))
        if r is not None:
            reactions.append(r)
    arr = np.asarray(reactions, dtype=float)
    return Metrics(
        acc=step_accuracy(pred, y, lengths),
        acc_last=float(last.mean()),
        per_class_acc=per_class,
        confusion=conf.tolist(),
        classes=list(classes),
        reaction_median=float(np.median(arr)) if arr.size else None,
        reaction_mean=float(arr.mean()) if arr.size else None,
        reaction_p90=float(np.percentile(arr, 90)) if arr.size else None,
        settled=len(reactions),
        with_onset=with_onset,
        n_trajectories=int(len(y)),
        n_steps=int(mask.sum()),
    )


def evaluate_model(
    model: ContactLSTM,
    seqs: Sequences,
    classes: Sequence[str],
    onsets: Sequence[int | None] | None = None,
    *,
    precision: Precision = "fp32",
) -> Metrics:
    """Predict every step of ``seqs`` (already column-selected) and compute :class:`Metrics`."""
    return compute_metrics(predict(model, seqs, precision=precision), seqs, classes, onsets)
