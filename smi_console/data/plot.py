"""The dataset figure: one representative trajectory per class as a heatmap strip.

Each row is a class, each column a modality, each panel cells (43) x time (steps):

* force: the sum of a cell's three force points (frame units);
* proximity: the cell's proximity value;
* acceleration: how far a cell's three axes move from their median over the trajectory
  (sum of absolute deviations), which shows vibration and tilt without the gravity offset.

The representative of a class is its trajectory closest to the class mean of the
per-column time averages (a cheap medoid). A dashed line marks the onset of the target
motion when the metadata knows it (trick 2).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from smi_console.classes import CLASS_SLUGS, display_name
from smi_console.errors import ShapeError
from smi_console.skin.frame import FRAME_WIDTH, N_CELLS, N_CHANNELS, RATE_HZ


def modality_images(x: np.ndarray) -> dict[str, np.ndarray]:
    """``(T, 301)`` trajectory → ``{"force", "proximity", "acceleration"}`` ``(43, T)`` images."""
    cells = np.asarray(x, dtype=np.float32).reshape(-1, N_CELLS, N_CHANNELS)
    acc = cells[:, :, 4:7]
    return {
        "force": cells[:, :, 0:3].sum(axis=2).T,
        "proximity": cells[:, :, 3].T,
        "acceleration": np.abs(acc - np.median(acc, axis=0, keepdims=True)).sum(axis=2).T,
    }


def representatives(X: np.ndarray, y: np.ndarray) -> dict[int, int]:
    """Index of the trajectory nearest to its class mean profile, for every class in ``y``."""
    feats = X.mean(axis=1)
    out: dict[int, int] = {}
    for c in np.unique(y):
        idx = np.flatnonzero(y == c)
        centre = feats[idx].mean(axis=0)
        out[int(c)] = int(idx[np.argmin(np.linalg.norm(feats[idx] - centre, axis=1))])
    return out


def _unpack(store_or_arrays: Any) -> tuple[np.ndarray, np.ndarray, Sequence[Any] | None]:
    if hasattr(store_or_arrays, "arrays"):
        store_or_arrays = store_or_arrays.arrays()
    X, y = np.asarray(store_or_arrays[0]), np.asarray(store_or_arrays[1])
    metas = store_or_arrays[2] if len(store_or_arrays) > 2 else None
    if X.ndim != 3 or X.shape[2] != FRAME_WIDTH or len(y) != len(X):
        raise ShapeError(
            f"expected X (N, T, {FRAME_WIDTH}) and y (N,), got {X.shape} and {y.shape}"
        )
    return X, y, metas


def plot_dataset(
    store_or_arrays: Any,
    out_png: str | os.PathLike[str],
    *,
    classes: Sequence[str] = CLASS_SLUGS,
    title: str | None = None,
) -> dict[str, int]:
    """Draw one representative trajectory per class and save the PNG.

    Args:
        store_or_arrays: a :class:`~smi_console.data.store.Store` or ``(X, y[, records])``
            with ``X (N, T, 301)`` and ``y`` indices into ``classes``.
        out_png: where to write the figure.
        classes: label order of ``y``.
        title: figure title.

    Returns:
        class slug → index (into ``X``) of the trajectory drawn.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    X, y, metas = _unpack(store_or_arrays)
    reps = representatives(X, y) if len(X) else {}
    rows = sorted(reps)
    fig, axes = plt.subplots(
        max(len(rows), 1), 3, figsize=(12, 1.0 + 1.1 * max(len(rows), 1)), squeeze=False
    )
    t_end = X.shape[1] / RATE_HZ if len(X) else 1.0
    scales = {"force": (0.0, 1.5), "proximity": (0.0, 1.0), "acceleration": (0.0, 0.15)}
    for r, c in enumerate(rows):
        i = reps[c]
        images = modality_images(X[i])
        meta = getattr(metas[i], "meta", metas[i]) if metas is not None else None
        onset = getattr(meta, "onset_step", None)
        for k, (name, img) in enumerate(images.items()):
            ax = axes[r, k]
            lo, hi = scales[name]
            ax.imshow(
                img,
                aspect="auto",
                origin="lower",
                cmap="magma",
                vmin=lo,
                vmax=hi,
                extent=(0.0, t_end, -0.5, N_CELLS - 0.5),
                interpolation="nearest",
            )
            if onset:
                ax.axvline(onset / RATE_HZ, color="cyan", ls="--", lw=0.8)
            ax.set_yticks([])
            if r == 0:
                ax.set_title(name)
            if r < len(rows) - 1:
                ax.set_xticks([])
            else:
                ax.set_xlabel("time (s)")
            if k == 0:
                label = display_name(classes[c]) if c < len(classes) else str(c)
                ax.set_ylabel(label, rotation=0, ha="right", va="center", fontsize=8)
    if not rows:
        axes[0, 0].text(0.5, 0.5, "empty dataset", ha="center")
    fig.suptitle(title or "one representative trajectory per class (rows: cells 0-42)")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(out_png, dpi=90)
    plt.close(fig)
    return {classes[c] if c < len(classes) else str(c): reps[c] for c in rows}


def plot_trajectory(
    x: np.ndarray, out_png: str | os.PathLike[str], *, title: str = "", onset: int | None = None
) -> None:
    """One trajectory's sensor signature: the three modality images and the total force.

    Args:
        x: ``(T, 301)`` frames.
        out_png: where to write the figure.
        title: figure title.
        onset: frame of the target motion's start, drawn as a dashed line.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.asarray(x, dtype=np.float32)
    if x.ndim != 2 or x.shape[1] != FRAME_WIDTH:
        raise ShapeError(f"expected one trajectory (T, {FRAME_WIDTH}), got {x.shape}")
    images = modality_images(x)
    t_end = len(x) / RATE_HZ
    fig, axes = plt.subplots(4, 1, figsize=(6.0, 5.6), sharex=True)
    scales = {"force": (0.0, 1.5), "proximity": (0.0, 1.0), "acceleration": (0.0, 0.15)}
    for ax, (name, img) in zip(axes, images.items(), strict=False):
        ax.imshow(
            img,
            aspect="auto",
            origin="lower",
            cmap="magma",
            vmin=scales[name][0],
            vmax=scales[name][1],
            extent=(0.0, t_end, -0.5, N_CELLS - 0.5),
            interpolation="nearest",
        )
        ax.set_ylabel(f"{name}\ncell", fontsize=8)
    t = np.arange(len(x)) / RATE_HZ
    axes[3].plot(t, images["force"].sum(axis=0), color="k", lw=1)
    axes[3].set_ylabel("total force\n(frame units)", fontsize=8)
    axes[3].set_xlabel("time (s)")
    if onset:
        for ax in axes:
            ax.axvline(onset / RATE_HZ, color="cyan", ls="--", lw=0.8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out_png, dpi=80)
    plt.close(fig)
