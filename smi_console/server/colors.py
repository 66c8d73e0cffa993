"""Heatmap values and colours shared by the 3D view and the page (which mirrors them).

A cell's value for a modality is a number in [0, 1]: ``force`` the mean of its three pad
readings, ``proximity`` its proximity reading, ``acceleration`` the magnitude of the
specific force's deviation from mid-scale (0.5 encodes zero), ``combined`` the largest
of the three. ``web/js/draw.js`` computes the same values from the streamed frames and
reads the colour stops from ``/api/meta``; both colour ``sqrt(value)``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from smi_console.errors import UnknownNameError
from smi_console.skin.frame import FRAME_WIDTH, N_CELLS, N_CHANNELS

HeatModality = Literal["force", "proximity", "acceleration", "combined"]
HEAT_MODALITIES: tuple[HeatModality, ...] = ("force", "proximity", "acceleration", "combined")

# (position, (r, g, b)) stops of the colour map, dark (0) to bright (1).
COLOR_STOPS: tuple[tuple[float, tuple[int, int, int]], ...] = (
    (0.0, (16, 20, 48)),
    (0.25, (64, 24, 120)),
    (0.5, (182, 54, 122)),
    (0.75, (246, 125, 21)),
    (1.0, (252, 255, 164)),
)
_POS = np.array([p for p, _ in COLOR_STOPS])
_RGB = np.array([c for _, c in COLOR_STOPS], dtype=np.float64)


def cell_values(frames: np.ndarray, modality: HeatModality) -> np.ndarray:
    """Per-cell values in [0, 1] of ``(..., 301)`` frames → ``(..., 43)``."""
    if modality not in HEAT_MODALITIES:
        raise UnknownNameError("heatmap modality", modality, HEAT_MODALITIES)
    f = np.asarray(frames, np.float32)
    cells = f.reshape(*f.shape[:-1], N_CELLS, N_CHANNELS)
    force = cells[..., 0:3].mean(axis=-1)
    prox = cells[..., 3]
    acc = np.clip(2.0 * np.linalg.norm(cells[..., 4:7] - 0.5, axis=-1), 0.0, 1.0)
    if modality == "force":
        return force
    if modality == "proximity":
        return prox
    if modality == "acceleration":
        return acc
    return np.maximum(np.maximum(force, prox), acc)


def colormap(values: np.ndarray) -> np.ndarray:
    """Values in [0, 1] → uint8 RGB colours, shape ``values.shape + (3,)``.

    The map is applied to ``sqrt(value)`` so that light touches (a few percent of the
    firmware range) are visible.
    """
    v = np.sqrt(np.clip(np.asarray(values, np.float64), 0.0, 1.0))
    out = np.stack([np.interp(v, _POS, _RGB[:, k]) for k in range(3)], axis=-1)
    return np.round(out).astype(np.uint8)


def heat_colors(frame: np.ndarray, modality: HeatModality) -> np.ndarray:
    """``(301,)`` patch frame → ``(43, 3)`` uint8 cell colours."""
    if np.shape(frame)[-1] != FRAME_WIDTH:
        raise UnknownNameError("frame width", np.shape(frame)[-1], (FRAME_WIDTH,))
    return colormap(cell_values(frame, modality))
