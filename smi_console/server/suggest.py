"""Which classes to record next, from validation confusion and class counts."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from smi_console.classes import CLASS_SLUGS


def suggestions(
    metrics: Mapping[str, Any] | None, counts: Mapping[str, int], *, top: int = 5
) -> list[dict[str, Any]]:
    """Up to ``top`` classes ranked by need, each with the reason.

    A class scores ``(1 - per-class ACC)`` plus a bonus when it is under-represented
    (fewer than half the median count). A class without a validation ACC (``None`` or
    NaN: it had no validation samples) gets no accuracy term; its reason says so. The
    reason names the class it is most confused with, read from the confusion matrix
    (rows = true, columns = predicted).

    Args:
        metrics: ``per_class`` (17 accuracies) and ``confusion`` (17×17), either optional.
        counts: trajectories per class slug.
    """
    n = len(CLASS_SLUGS)
    acc = np.ones(n)
    conf = None
    if metrics:
        pc = metrics.get("per_class")
        if isinstance(pc, Mapping):
            pc = [pc.get(c, 1.0) for c in CLASS_SLUGS]
        if pc is not None and len(pc) == n:
            acc = np.array([np.nan if v is None else v for v in pc], dtype=float)
        cm = metrics.get("confusion")
        if cm is not None and np.shape(cm) == (n, n):
            conf = np.nan_to_num(np.array(cm, dtype=float), nan=0.0)
    unknown = ~np.isfinite(acc)  # no validation samples of the class (null or NaN)
    acc = np.where(unknown, 1.0, acc)  # not ranked by accuracy, said so in the reason
    cnt = np.array([float(counts.get(c, 0)) for c in CLASS_SLUGS])
    med = float(np.median(cnt)) if cnt.any() else 0.0
    scarce = cnt < 0.5 * med if med > 0 else cnt == 0
    score = (1.0 - acc) + 0.5 * scarce
    out = []
    for i in np.argsort(-score, kind="stable")[:top]:
        if score[i] <= 0:
            break
        reasons = []
        if acc[i] < 1.0:
            reasons.append(f"val ACC {acc[i]:.0%}")
            if conf is not None:
                row = conf[i].copy()
                row[i] = -1
                j = int(row.argmax())
                if row[j] > 0:
                    reasons.append(f"confused with {CLASS_SLUGS[j]}")
        if unknown[i]:
            reasons.append("no validation ACC (no validation samples)")
        if scarce[i]:
            reasons.append(f"only {int(cnt[i])} trajectories")
        out.append(
            {"class": CLASS_SLUGS[i], "score": round(float(score[i]), 3), "why": ", ".join(reasons)}
        )
    return out
