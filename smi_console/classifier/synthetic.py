"""Synthetic trajectories for tests and benchmarks (no simulator needed).

Each class has its own spatial pattern over the columns and its own temporal profile;
a trajectory starts in the middle of a random *prior* class and switches to its target
class at a random onset (the paper's trick 2), plus noise, clipped to [0, 1].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smi_console.skin.frame import FRAME_WIDTH


@dataclass(frozen=True)
class SyntheticData:
    """Arrays shaped like a store export.

    Attributes:
        x: ``(N, T, W)`` float32 frames in [0, 1].
        y: ``(N,)`` int64 target class.
        onsets: ``(N,)`` step at which the target motion starts.
        prior: ``(N,)`` class in progress before the onset.
    """

    x: np.ndarray
    y: np.ndarray
    onsets: np.ndarray
    prior: np.ndarray


def synthetic_dataset(
    n: int,
    steps: int = 375,
    *,
    width: int = FRAME_WIDTH,
    n_classes: int = 17,
    seed: int = 0,
    noise: float = 0.05,
    onset_range: tuple[int, int] = (20, 120),
) -> SyntheticData:
    """``n`` trajectories of ``steps`` frames; classes balanced (round robin)."""
    rng = np.random.default_rng(seed)
    pattern_rng = np.random.default_rng(12345)  # the class patterns do not depend on seed
    patterns = pattern_rng.uniform(0.0, 1.0, size=(n_classes, width)) ** 3
    freqs = pattern_rng.uniform(0.5, 3.0, size=n_classes)
    y = np.arange(n) % n_classes
    rng.shuffle(y)
    prior = rng.integers(0, n_classes, size=n)
    lo, hi = onset_range
    onsets = rng.integers(min(lo, steps - 1), max(min(hi, steps), min(lo, steps - 1) + 1), size=n)
    t = np.arange(steps) / 100.0
    x = np.empty((n, steps, width), dtype=np.float32)
    for i in range(n):
        amp_prior = 0.5 + 0.4 * np.sin(2 * np.pi * freqs[prior[i]] * t + rng.uniform(0, 6.3))
        amp_tgt = 0.5 + 0.4 * np.sin(2 * np.pi * freqs[y[i]] * t + rng.uniform(0, 6.3))
        before = t < onsets[i] / 100.0
        sig = np.where(
            before[:, None],
            amp_prior[:, None] * patterns[prior[i]],
            amp_tgt[:, None] * patterns[y[i]],
        )
        sig = sig + noise * rng.standard_normal((steps, width))
        x[i] = np.clip(sig, 0.0, 1.0)
    return SyntheticData(x=x, y=y.astype(np.int64), onsets=onsets, prior=prior)
