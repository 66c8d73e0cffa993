"""A summary of a store: counts, array shape, value ranges (``smi-console dataset info``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from smi_console.data.schema import DB_COMPANIONS
from smi_console.data.store import COUNT_BY, Store
from smi_console.skin.frame import FRAME_WIDTH, MODALITIES, modality_columns


def dataset_info(store: Store, *, ranges: bool = True) -> dict[str, Any]:
    """Summarise ``store`` as a JSON-ready dict.

    Args:
        store: an open store.
        ranges: also read every signal for per-modality min/mean/max (streams the data).

    Returns:
        ``path``, ``schema_version``, ``n_trajectories`` (live), ``n_deleted``, ``shape``
        (N, T, 301; T is ``None`` when lengths differ), ``counts`` per label, side,
        operator, support and source, ``ranges`` per modality, ``data_hash``, ``bytes``.
    """
    recs = store.records()
    steps = sorted({r.steps for r in recs})
    info: dict[str, Any] = {
        "path": str(store.path),
        "schema_version": store.schema_version,
        "n_trajectories": len(recs),
        "n_deleted": len(store.records(include_deleted=True)) - len(recs),
        "shape": [
            len(recs),
            steps[0] if len(steps) == 1 else (None if steps else store.steps),
            FRAME_WIDTH,
        ],
        "counts": {by: store.counts(by) for by in COUNT_BY},
        "data_hash": store.data_hash(),
        "bytes": sum(
            (store.path / n).stat().st_size for n in DB_COMPANIONS if (store.path / n).exists()
        ),
    }
    if ranges:
        info["ranges"] = _ranges(store, [r.id for r in recs])
    return info


def _ranges(store: Store, ids: list[int]) -> dict[str, dict[str, float | None]]:
    cols = {m: modality_columns(m) for m in MODALITIES}
    lo = {m: np.inf for m in MODALITIES}
    hi = {m: -np.inf for m in MODALITIES}
    total = dict.fromkeys(MODALITIES, 0.0)
    count = dict.fromkeys(MODALITIES, 0)
    for signals, _ in store.iter_trajectories(ids):
        for m, c in cols.items():
            part = signals[:, c]
            lo[m] = min(lo[m], float(part.min()))
            hi[m] = max(hi[m], float(part.max()))
            total[m] += float(part.sum(dtype=np.float64))
            count[m] += part.size
    return {
        m: {
            "min": lo[m] if count[m] else None,
            "mean": total[m] / count[m] if count[m] else None,
            "max": hi[m] if count[m] else None,
        }
        for m in MODALITIES
    }


def format_info(info: dict[str, Any]) -> str:
    """Human-readable text of :func:`dataset_info`'s result."""
    n, t, w = info["shape"]
    lines = [
        f"store      {info['path']} (schema v{info['schema_version']}, {info['bytes'] / 1e6:.1f} MB)",
        f"arrays     X ({n}, {t if t is not None else 'varies'}, {w}) float32; "
        f"{info['n_deleted']} deleted not counted",
        f"data hash  {info['data_hash']}",
    ]
    for by, counts in info["counts"].items():
        shown = ", ".join(f"{k} {v}" for k, v in counts.items()) or "-"
        lines.append(f"{by:<10} {shown}")
    for m, r in info.get("ranges", {}).items():
        if r["min"] is None:
            lines.append(f"{m:<12} -")
        else:
            lines.append(f"{m:<12} min {r['min']:.4f}  mean {r['mean']:.4f}  max {r['max']:.4f}")
    return "\n".join(lines)
