"""How much class information a window of the recordings holds: a check that is not ours.

A linear classifier on simple features of one window per trajectory (per column: the
mean, the standard deviation and the change from the window's first third to its last
third), ridge-regularised with the ridge chosen by leave-one-out on each training fold,
scored by stratified k-fold cross-validation. It answers "could anything tell the classes
apart from this part of the data?", e.g. the first 0.3 s after the action begins, without
training an LSTM. It is a lower bound on what the window holds (a linear model on three
summaries), not a classifier to deploy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

from smi_console.errors import ConfigError

Anchor = Literal["action", "onset", "start", "end"]
ANCHORS: tuple[Anchor, ...] = ("action", "onset", "start", "end")
RIDGES = (0.1, 1.0, 10.0, 100.0, 1000.0, 10000.0)  # candidate ridges (standardised features)


@dataclass(frozen=True)
class Separability:
    """Cross-validated accuracy of the window classifier.

    Attributes:
        anchor: where the window starts (``action``: the trajectory's ``action_step``;
            ``onset``: its ``onset_step``; ``start``: step 0; ``end``: the last steps).
        seconds: window length (s).
        accuracy: mean accuracy over the folds.
        accuracy_std: its standard deviation over the folds.
        per_class: accuracy per class over all held-out predictions.
        chance: the accuracy of always answering the most frequent class.
        n_trajectories: trajectories used.
        folds: cross-validation folds.
    """

    anchor: Anchor
    seconds: float
    accuracy: float
    accuracy_std: float
    per_class: dict[str, float]
    chance: float
    n_trajectories: int
    folds: int

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return asdict(self)

    def __str__(self) -> str:
        return (
            f"{self.seconds:g} s from {self.anchor}: {self.accuracy:.3f} ± "
            f"{self.accuracy_std:.3f} ({self.folds}-fold, {self.n_trajectories} trajectories, "
            f"chance {self.chance:.3f})"
        )


def window_starts(
    anchor: Anchor,
    steps: int,
    width: int,
    action_steps: Sequence[int | None],
    onsets: Sequence[int | None],
) -> np.ndarray:
    """First step of each trajectory's window (clipped so the window fits)."""
    n = len(action_steps)
    if anchor == "start":
        start = np.zeros(n, np.int64)
    elif anchor == "end":
        start = np.full(n, steps - width, np.int64)
    else:
        primary = action_steps if anchor == "action" else onsets
        start = np.array(
            [
                (a if a is not None else (o if o is not None else 0))
                for a, o in zip(primary, onsets)
            ],
            np.int64,
        )
    return np.clip(start, 0, steps - width)


def window_features(x: np.ndarray, starts: np.ndarray, width: int) -> np.ndarray:
    """``(N, 3 * C)`` features of the windows ``x[n, s:s+width]`` of ``x (N, T, C)``."""
    idx = starts[:, None] + np.arange(width)[None, :]
    w = np.take_along_axis(x, idx[:, :, None], axis=1).astype(np.float64)
    third = max(width // 3, 1)
    change = w[:, -third:].mean(1) - w[:, :third].mean(1)
    return np.concatenate([w.mean(1), w.std(1), change], axis=1)


def _ridge_fit_predict(xtr: np.ndarray, ytr: np.ndarray, xte: np.ndarray, n_cls: int) -> np.ndarray:
    """Scores ``(len(xte), n_cls)`` of a one-vs-rest ridge, its ridge picked by
    leave-one-out on the training rows (closed form, kernel form: N << features)."""
    mu, sd = xtr.mean(0), xtr.std(0) + 1e-8
    a, b = (xtr - mu) / sd, (xte - mu) / sd
    targets = -np.ones((len(ytr), n_cls))
    targets[np.arange(len(ytr)), ytr] = 1.0
    offset = targets.mean(0)
    t = targets - offset
    evals, evecs = np.linalg.eigh(a @ a.T)
    evals = np.clip(evals, 0.0, None)
    proj = evecs.T @ t
    best, best_acc = RIDGES[0], -1.0
    for lam in RIDGES:
        shrink = evals / (evals + lam)
        fitted = evecs @ (shrink[:, None] * proj)
        hat = (evecs**2) @ shrink  # diagonal of the hat matrix
        loo = t - (t - fitted) / (1.0 - hat)[:, None]
        acc = float(np.mean(np.argmax(loo, 1) == ytr))
        if acc > best_acc:
            best, best_acc = lam, acc
    alpha = evecs @ (proj / (evals + best)[:, None])
    return b @ (a.T @ alpha) + offset


def separability(
    x: np.ndarray,
    y: np.ndarray,
    classes: Sequence[str],
    action_steps: Sequence[int | None],
    onsets: Sequence[int | None],
    *,
    anchor: Anchor = "action",
    seconds: float = 0.3,
    folds: int = 5,
    seed: int = 0,
    rate_hz: float = 100.0,
) -> Separability:
    """Cross-validated accuracy of a ridge classifier on one window per trajectory.

    Args:
        x: ``(N, T, C)`` trajectories.
        y: ``(N,)`` class indices into ``classes``.
        classes: class slugs.
        action_steps, onsets: per trajectory (``None`` if unknown; ``action`` falls back
            to the onset, then to step 0).
        anchor: where each window starts.
        seconds: window length.
        folds: stratified cross-validation folds (each class spread over them).
        seed: fold assignment seed.
        rate_hz: frame rate of ``x``.
    """
    if anchor not in ANCHORS:
        raise ConfigError(f"anchor must be one of {', '.join(ANCHORS)}, got {anchor!r}")
    n, steps = x.shape[:2]
    width = int(round(seconds * rate_hz))
    if not 1 <= width <= steps:
        raise ConfigError(f"the window must be 1 step to {steps / rate_hz:g} s, got {seconds} s")
    if folds < 2 or np.bincount(y).max() < folds:
        raise ConfigError(f"need >= 2 folds and at least {folds} trajectories of some class")
    feats = window_features(x, window_starts(anchor, steps, width, action_steps, onsets), width)
    rng = np.random.default_rng(seed)
    fold = np.empty(n, np.int64)
    for c in np.unique(y):
        rows = rng.permutation(np.flatnonzero(y == c))
        fold[rows] = (np.arange(len(rows)) + int(rng.integers(folds))) % folds
    pred = np.empty(n, np.int64)
    accs = []
    for k in range(folds):
        te, tr = fold == k, fold != k
        if not te.any():
            continue
        pred[te] = np.argmax(_ridge_fit_predict(feats[tr], y[tr], feats[te], len(classes)), 1)
        accs.append(float(np.mean(pred[te] == y[te])))
    per_class = {
        classes[c]: float(np.mean(pred[y == c] == c)) for c in np.unique(y) if (y == c).any()
    }
    return Separability(
        anchor=anchor,
        seconds=float(seconds),
        accuracy=float(np.mean(accs)),
        accuracy_std=float(np.std(accs)),
        per_class=per_class,
        chance=float(np.bincount(y).max() / n),
        n_trajectories=int(n),
        folds=len(accs),
    )
