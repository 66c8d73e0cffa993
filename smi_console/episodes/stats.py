"""Per-feature statistics as LeRobot keeps them (``meta/stats.json`` and the episodes'
``stats/...`` columns): min, max, mean, std, count and the 1/10/50/90/99 % quantiles.

An episode's quantiles are exact; the dataset's are the count-weighted mean of the
episodes' (LeRobot aggregates the same way), its mean and std exact (parallel algorithm).
"""

from __future__ import annotations

import numpy as np

QUANTILES: tuple[float, ...] = (0.01, 0.10, 0.50, 0.90, 0.99)
QUANTILE_KEYS: tuple[str, ...] = tuple(f"q{round(q * 100):02d}" for q in QUANTILES)

Stats = dict[str, np.ndarray]


def feature_stats(values: np.ndarray) -> Stats:
    """Statistics of one feature over an episode's frames.

    Args:
        values: ``(T,)`` for a scalar feature or ``(T, D)`` for a vector one.

    Returns:
        ``min``, ``max``, ``mean``, ``std`` and the quantiles, each ``(1,)`` for a scalar
        feature and ``(D,)`` for a vector one; ``count`` is ``(1,)``.
    """
    a = np.asarray(values, np.float64)
    a = a.reshape(len(a), -1)
    out: Stats = {
        "min": a.min(axis=0),
        "max": a.max(axis=0),
        "mean": a.mean(axis=0),
        "std": a.std(axis=0),
        "count": np.array([len(a)], np.int64),
    }
    for key, q in zip(QUANTILE_KEYS, np.quantile(a, QUANTILES, axis=0), strict=True):
        out[key] = q
    return out


def aggregate(parts: list[Stats]) -> Stats:
    """The statistics of several episodes' frames together (``parts`` from
    :func:`feature_stats` of one feature)."""
    counts = np.array([p["count"][0] for p in parts], np.float64)[:, None]
    total = counts.sum()
    means = np.stack([p["mean"] for p in parts])
    mean = (means * counts).sum(axis=0) / total
    var = ((np.stack([p["std"] for p in parts]) ** 2 + (means - mean) ** 2) * counts).sum(
        axis=0
    ) / total
    out: Stats = {
        "min": np.min([p["min"] for p in parts], axis=0),
        "max": np.max([p["max"] for p in parts], axis=0),
        "mean": mean,
        "std": np.sqrt(var),
        "count": np.array([int(total)], np.int64),
    }
    for key in QUANTILE_KEYS:
        out[key] = (np.stack([p[key] for p in parts]) * counts).sum(axis=0) / total
    return out


def to_json(stats: dict[str, Stats]) -> dict[str, dict[str, list]]:
    """``{feature: {stat: list}}`` for ``meta/stats.json``."""
    return {k: {s: v.tolist() for s, v in st.items()} for k, st in stats.items()}
