"""PNG figures of a training run: the learning curve and the confusion matrix."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def learning_curve_png(history: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Loss (left axis) and train/validation ACC (right axis) per epoch."""
    plt = _pyplot()
    ep = [h["epoch"] for h in history]
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=100)
    ax.plot(ep, [h["loss"] for h in history], color="tab:gray", label="loss (eq. 6)")
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss per trajectory")
    ax2 = ax.twinx()
    ax2.plot(ep, [h["train_acc"] for h in history], color="tab:blue", label="train ACC")
    ax2.plot(
        ep,
        [np.nan if h["val_acc"] is None else h["val_acc"] for h in history],
        color="tab:orange",
        marker="o",  # epochs without validation (validate_every > 1) leave gaps
        markersize=3,
        label="validation ACC",
    )
    ax2.set_ylim(0.0, 1.0)
    ax2.set_ylabel("ACC (eq. 11)")
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], loc="center right", fontsize=8)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    plt.close(fig)
    return out


def confusion_png(
    confusion: Sequence[Sequence[int]], classes: Sequence[str], path: str | Path
) -> Path:
    """Row-normalised confusion matrix (true class rows, predicted columns)."""
    plt = _pyplot()
    conf = np.asarray(confusion, dtype=float)
    rows = conf.sum(1, keepdims=True)
    frac = np.divide(conf, rows, out=np.zeros_like(conf), where=rows > 0)
    n = len(classes)
    fig, ax = plt.subplots(figsize=(1.8 + 0.42 * n, 1.4 + 0.38 * n), dpi=100)
    im = ax.imshow(frac, vmin=0.0, vmax=1.0, cmap="Blues")
    ax.set_xticks(range(n), classes, rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(n), classes, fontsize=7)
    ax.set_xlabel("predicted")
    ax.set_ylabel("true")
    for i in range(n):
        for j in range(n):
            if frac[i, j] >= 0.01:
                color = "white" if frac[i, j] > 0.5 else "black"
                ax.text(
                    j,
                    i,
                    f"{100 * frac[i, j]:.0f}",
                    ha="center",
                    va="center",
                    fontsize=6,
                    color=color,
                )
    fig.colorbar(im, ax=ax, fraction=0.04)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    plt.close(fig)
    return out
