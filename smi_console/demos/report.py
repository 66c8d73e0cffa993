"""Many runs of a task: the success rate with its 95 % interval, times, error counts."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

Summary = dict[str, float | int | str | bool | None]


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % by default)."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def aggregate(runs: Sequence[Summary]) -> Summary:
    """The summary of ``runs`` (each a ``DemoResult.summary()``)."""
    n = len(runs)
    ok = [r for r in runs if r["success"]]
    lo, hi = wilson(len(ok), n)
    times = [float(r["time_s"]) for r in ok]  # type: ignore[arg-type]
    motions = [int(r["motions"]) for r in runs]  # type: ignore[arg-type]
    return {
        "task": str(runs[0]["task"]) if runs else "",
        "model": str(runs[0]["model"]) if runs else "",
        "runs": n,
        "successes": len(ok),
        "success_rate": len(ok) / n if n else 0.0,
        "ci95_low": round(lo, 3),
        "ci95_high": round(hi, 3),
        "median_time_s": round(float(np.median(times)), 2) if times else None,
        "median_motions": float(np.median(motions)) if motions else None,
        "misclassified": sum(int(r["misclassified"]) for r in runs),  # type: ignore[arg-type]
        "opposite": sum(int(r["opposite"]) for r in runs),  # type: ignore[arg-type]
        "motions": sum(motions),
        "safety_stops": sum(int(r["safety_stops"]) for r in runs),  # type: ignore[arg-type]
        "redos": sum(int(r.get("redos", 0)) for r in runs),  # type: ignore[arg-type]
        "spurious_per_min": round(
            60.0
            * sum(int(r.get("spurious", 0)) for r in runs)  # type: ignore[arg-type]
            / max(sum(float(r["time_s"]) for r in runs), 1e-9),  # type: ignore[arg-type]
            2,
        ),
    }


def format_table(runs: Sequence[Summary], total: Summary) -> str:
    """The per-seed lines and the summary, as printed by ``smi-console demo``."""
    lines = [
        f"{'seed':>4}  {'result':<8} {'time s':>7} {'motions':>7} {'miscl.':>6} {'opp.':>4} "
        f"{'stops':>5} {'redos':>5}  why"
    ]
    for r in runs:
        lines.append(
            f"{r['seed']:>4}  {'success' if r['success'] else 'FAILED':<8} {r['time_s']:>7} "
            f"{r['motions']:>7} {r['misclassified']:>6} {r['opposite']:>4} {r['safety_stops']:>5}"
            f" {r.get('redos', 0):>5}  {r['failure'] or ''}"
        )
    t = total
    med = "—" if t["median_time_s"] is None else f"{t['median_time_s']} s"
    lines.append(
        f"{t['task']} with {t['model']}: {t['successes']}/{t['runs']} succeeded "
        f"({100 * float(t['success_rate']):.0f} %, 95 % interval "  # type: ignore[arg-type]
        f"{100 * float(t['ci95_low']):.0f}–{100 * float(t['ci95_high']):.0f} %), "  # type: ignore[arg-type]
        f"median time {med}; {t['misclassified']} of {t['motions']} motions misclassified "
        f"({t['opposite']} the opposite way), {t['safety_stops']} safety stops, "
        f"{t['redos']} times taken hold again, "
        f"{t['spurious_per_min']} spurious commands per minute on untouched patches"
    )
    return "\n".join(lines)
