"""Validated trajectory arrays for training and evaluation, and the stratified split."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smi_console.errors import InvalidFrameError, ShapeError, TrainingError


@dataclass(frozen=True)
class Sequences:
    """A batch of equal-width trajectories, padded to a common length.

    Attributes:
        x: ``(N, T, D)`` float32 frames (padding after each trajectory's end is ignored).
        y: ``(N,)`` int64 class index of each trajectory.
        lengths: ``(N,)`` int64 number of valid steps of each trajectory (``1..T``).
    """

    x: np.ndarray
    y: np.ndarray
    lengths: np.ndarray

    @property
    def n(self) -> int:
        """Number of trajectories."""
        return int(self.x.shape[0])

    def subset(self, idx: np.ndarray) -> Sequences:
        """The trajectories at ``idx``; a view when ``idx`` is a contiguous ascending range."""
        idx = np.asarray(idx, dtype=np.int64)
        if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
            sl = slice(int(idx[0]), int(idx[0]) + idx.size)
            return Sequences(self.x[sl], self.y[sl], self.lengths[sl])
        return Sequences(self.x[idx], self.y[idx], self.lengths[idx])


def make_sequences(
    x: np.ndarray,
    y: np.ndarray,
    *,
    n_classes: int,
    lengths: np.ndarray | None = None,
    mask: np.ndarray | None = None,
    check_finite: bool = True,
) -> Sequences:
    """Validate arrays into :class:`Sequences`.

    Args:
        x: ``(N, T, D)`` frames.
        y: ``(N,)`` integer labels in ``[0, n_classes)``.
        n_classes: number of classes the labels index.
        lengths: valid steps per trajectory (default: all ``T``).
        mask: ``(N, T)`` boolean alternative to ``lengths``; must be true on a prefix.
        check_finite: reject NaN/inf frames (costs one pass over ``x``).

    Raises:
        TrainingError: no trajectories, or labels out of range.
        ShapeError: inconsistent shapes.
        InvalidFrameError: NaN/inf frames or a non-prefix mask.
    """
    x = np.asarray(x)
    if x.ndim != 3:
        raise ShapeError(f"frames must be (trajectories, steps, width), got shape {x.shape}")
    n, t, _ = x.shape
    if n == 0 or t == 0:
        raise TrainingError(f"the dataset is empty (shape {x.shape}): add trajectories first")
    x = x.astype(np.float32, copy=False)
    y = np.asarray(y)
    if y.shape != (n,):
        raise ShapeError(f"labels must be ({n},) for {n} trajectories, got {y.shape}")
    if not np.issubdtype(y.dtype, np.integer):
        raise TrainingError(f"labels must be integer class indices, got dtype {y.dtype}")
    if y.min() < 0 or y.max() >= n_classes:
        raise TrainingError(
            f"labels must lie in [0, {n_classes}), got range [{y.min()}, {y.max()}]"
        )
    if mask is not None:
        if lengths is not None:
            raise TrainingError("give either lengths or mask, not both")
        lengths = _lengths_from_mask(mask, n, t)
    if lengths is None:
        lengths = np.full(n, t, dtype=np.int64)
    lengths = np.asarray(lengths, dtype=np.int64)
    if lengths.shape != (n,):
        raise ShapeError(f"lengths must be ({n},), got {lengths.shape}")
    if lengths.min() < 1 or lengths.max() > t:
        raise TrainingError(f"lengths must lie in [1, {t}], got [{lengths.min()}, {lengths.max()}]")
    if check_finite and not np.isfinite(x).all():
        bad = int(np.count_nonzero(~np.isfinite(x).all(axis=(1, 2))))
        raise InvalidFrameError(f"{bad} trajectories contain NaN or inf frames")
    return Sequences(x, y.astype(np.int64), lengths)


def _lengths_from_mask(mask: np.ndarray, n: int, t: int) -> np.ndarray:
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (n, t):
        raise ShapeError(f"mask must be ({n}, {t}), got {mask.shape}")
    lengths = mask.sum(axis=1)
    if not np.array_equal(mask, np.arange(t)[None, :] < lengths[:, None]):
        raise InvalidFrameError("mask must be true on a prefix of each trajectory")
    return lengths


def stratified_split(
    y: np.ndarray, val_fraction: float = 0.2, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Split trajectory indices into train and validation, per class, seeded.

    Each class contributes ``round(val_fraction · n_c)`` trajectories to validation but
    always keeps at least one in training.

    Returns:
        ``(train_idx, val_idx)``, each sorted.
    """
    if not 0.0 <= val_fraction < 1.0:
        raise TrainingError(f"val_fraction must lie in [0, 1), got {val_fraction}")
    y = np.asarray(y)
    rng = np.random.default_rng(seed)
    val: list[np.ndarray] = []
    for c in np.unique(y):
        idx = np.flatnonzero(y == c)
        k = min(round(val_fraction * idx.size), idx.size - 1)
        val.append(rng.permutation(idx)[:k])
    val_idx = np.sort(np.concatenate(val)) if val else np.zeros(0, np.int64)
    train_idx = np.setdiff1d(np.arange(y.size), val_idx)
    return train_idx.astype(np.int64), val_idx.astype(np.int64)


def normalization_stats(seqs: Sequences, std_floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Per-column mean and standard deviation over all valid frames (std floored)."""
    d = seqs.x.shape[2]
    total = np.zeros(d)
    sq = np.zeros(d)
    count = 0
    for xi, li in zip(seqs.x, seqs.lengths, strict=True):
        v = xi[:li].astype(np.float64)
        total += v.sum(0)
        sq += np.square(v).sum(0)
        count += int(li)
    mean = total / count
    std = np.sqrt(np.maximum(sq / count - mean**2, 0.0))
    return mean.astype(np.float32), np.maximum(std, std_floor).astype(np.float32)
