"""Figures and the markdown summary of an experiment, from its job results."""

from __future__ import annotations

import json
import platform
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from smi_console.experiments.jobs import JobResult


def by_condition(results: Sequence[JobResult]) -> dict[str, list[JobResult]]:
    """Group results by condition, keeping the first-seen condition order."""
    groups: dict[str, list[JobResult]] = defaultdict(list)
    for r in results:
        groups[r.job.condition].append(r)
    return dict(groups)


def curve_spread(results: Sequence[JobResult], metric: str = "val_acc") -> float:
    """Seed dependence of a condition's learning curves: the std over seeds at each epoch,
    averaged over the last half of the epochs (0 with one seed or no curves)."""
    curves = [r.curves.get(metric) for r in results]
    curves = [c for c in curves if c]
    if len(curves) < 2:
        return 0.0
    n = min(len(c) for c in curves)
    y = np.array([c[:n] for c in curves], dtype=float)
    return float(y.std(axis=0, ddof=1)[n // 2 :].mean())


BESIDE_ACC = ("ceiling", "acc_after_action")
"""Final metrics reported beside the ACC, as their mean over seeds: the data's ceiling of
eq. 11 and eq. 11 over the steps at or after the action (see
:class:`~smi_console.classifier.evaluate.Metrics`)."""


def mean_metric(results: Sequence[JobResult], key: str) -> float | None:
    """Mean of a final metric over ``results``; ``None`` unless every result has it."""
    vals = [r.metrics.get(key) for r in results]
    if not vals or any(v is None for v in vals):
        return None
    return float(np.mean(np.asarray(vals, dtype=float)))


def condition_table(results: Sequence[JobResult], metric: str = "val_acc") -> list[dict[str, Any]]:
    """Per condition: seeds, mean, std, min and max of a final metric, the spread of its
    curves over seeds (:func:`curve_spread`), and the means of :data:`BESIDE_ACC`
    (``None`` where a result lacks them)."""
    rows = []
    for cond, rs in by_condition(results).items():
        vals = np.array([r.metrics[metric] for r in rs], dtype=float)
        rows.append(
            {
                "condition": cond,
                "seeds": len(rs),
                "mean": float(vals.mean()),
                "std": float(vals.std(ddof=1)) if len(vals) > 1 else 0.0,
                "min": float(vals.min()),
                "max": float(vals.max()),
                "curve_std": curve_spread(rs, metric),
                **{key: mean_metric(rs, key) for key in BESIDE_ACC},
            }
        )
    return rows


def plot_curves(
    results: Sequence[JobResult],
    out_png: Path,
    *,
    title: str,
    curve: str = "val_acc",
    reference: float | None = 0.95,
) -> Path:
    """Mean and spread (min–max band, ±1 std darker) over seeds per condition, like Fig. 5/7."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    for cond, rs in by_condition(results).items():
        n = min(len(r.curves[curve]) for r in rs)
        y = np.array([r.curves[curve][:n] for r in rs], dtype=float)
        x = np.arange(1, n + 1)
        mean, std = y.mean(0), y.std(0)
        (line,) = ax.plot(x, mean, label=f"{cond} (n={len(rs)})", lw=1.8)
        ax.fill_between(x, y.min(0), y.max(0), color=line.get_color(), alpha=0.12, lw=0)
        ax.fill_between(x, mean - std, mean + std, color=line.get_color(), alpha=0.25, lw=0)
        ceiling = mean_metric(rs, "ceiling") if curve == "val_acc" else None
        if ceiling is not None:
            ax.axhline(ceiling, ls=":", color=line.get_color(), lw=1.2, label=f"{cond} ceiling")
    if reference is not None:
        ax.axhline(reference, ls="--", color="k", lw=1, label=f"{reference:.0%}")
    ax.set_xlabel("epoch")
    ax.set_ylabel("validation ACC" if curve == "val_acc" else curve)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    out_png = Path(out_png)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png)
    plt.close(fig)
    return out_png


def environment() -> dict[str, str]:
    """Machine and versions, for the summary."""
    import mujoco
    import torch

    from smi_console import __version__

    return {
        "machine": f"{platform.node()} ({platform.machine()}, {platform.processor() or 'cpu'})",
        "python": platform.python_version(),
        "smi_console": __version__,
        "torch": torch.__version__,
        "mujoco": mujoco.__version__,
        "cuda": str(torch.cuda.is_available()),
    }


def write_summary(
    out_dir: Path,
    *,
    name: str,
    title: str,
    results: Sequence[JobResult],
    command: str,
    seconds: float,
    figures: Sequence[Path],
    notes: str = "",
    metric: str = "val_acc",
) -> Path:
    """Write ``summary.md`` and ``curves.json`` for an experiment; returns the markdown path."""
    out_dir = Path(out_dir)
    rows = condition_table(results, metric)
    curves = {
        r.job.key: {
            "condition": r.job.condition,
            "seed": r.job.seed,
            "curves": r.curves,
            "metrics": r.metrics,
        }
        for r in results
    }
    (out_dir / "curves.json").write_text(json.dumps(curves, indent=1))
    env = environment()
    lines = [
        f"# {title}",
        "",
        f"Final {metric} per condition (mean ± std over seeds):",
        "",
        *_table_lines(rows),
        "",
        "Curve spread over seeds: the std over seeds of the per-epoch curve, averaged over "
        "the last half of the epochs (how much the result depends on the seed along the "
        "way, not only at the end).",
    ]
    if any(row["ceiling"] is not None for row in rows):
        lines += [
            "",
            "Ceiling: the share of validation steps at or after each trajectory's action "
            "step (else its onset step; every step where neither is known), the best eq. 11 "
            "any classifier can reach on this data; ACC after action: eq. 11 over those "
            "steps only. Both are means over seeds of the final model's values.",
        ]
    lines += ["", *(f"![{Path(f).stem}]({Path(f).name})" for f in figures), ""]
    if notes:
        lines += [notes, ""]
    lines += [
        "## Provenance",
        "",
        f"- command: `{command}`",
        f"- duration: {seconds / 60:.1f} min of wall time for the jobs run now "
        f"({sum(r.seconds for r in results) / 60:.1f} min summed over all jobs)",
        *(f"- {k}: {v}" for k, v in env.items()),
        "",
    ]
    path = out_dir / "summary.md"
    path.write_text("\n".join(lines))
    (out_dir / "table.json").write_text(json.dumps({"name": name, "rows": rows}, indent=1))
    return path


def _table_lines(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The markdown table of :func:`condition_table`'s rows, the ceiling beside the mean."""

    def cell(v: float | None) -> str:
        return "n/a" if v is None else f"{v:.4f}"

    lines = [
        "| condition | seeds | mean | ceiling | ACC after action | std | min | max "
        "| curve spread over seeds |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            f"| {row['condition']} | {row['seeds']} | {row['mean']:.4f} "
            f"| {cell(row['ceiling'])} | {cell(row['acc_after_action'])} | {row['std']:.4f} "
            f"| {row['min']:.4f} | {row['max']:.4f} | {row['curve_std']:.4f} |"
        )
    return lines
