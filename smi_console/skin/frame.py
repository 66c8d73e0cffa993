"""The skin frame: what one patch reports at one 100 Hz tick.

A patch frame is 301 float32 values in [0, 1]: for each of the 43 cells, in the
canonical (mirrored) cell order, ``f1 f2 f3 p ax ay az``. A *skin frame* is both
patches stacked, shape ``(2, 301)``, row 0 = left, row 1 = right. The same layout is
stored, trained on, streamed to the browser and classified live.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Literal

import numpy as np

from smi_console.errors import InvalidFrameError, ShapeError, UnknownNameError

N_CELLS = 43
CHANNELS: tuple[str, ...] = ("f1", "f2", "f3", "p", "ax", "ay", "az")
N_CHANNELS = len(CHANNELS)
FRAME_WIDTH = N_CELLS * N_CHANNELS  # 301
RATE_HZ = 100.0
TRAJECTORY_STEPS = 375

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")
FRAME_SHAPE = (len(SIDES), FRAME_WIDTH)  # one skin frame: both patches, (2, 301)
Modality = Literal["force", "proximity", "acceleration"]
MODALITIES: tuple[Modality, ...] = ("force", "proximity", "acceleration")

_MODALITY_CHANNELS: dict[str, tuple[int, ...]] = {
    "force": (0, 1, 2),
    "proximity": (3,),
    "acceleration": (4, 5, 6),
}


def side_index(side: str) -> int:
    """Row of ``side`` in a skin frame (left = 0, right = 1)."""
    if side not in SIDES:
        raise UnknownNameError("patch side", side, SIDES)
    return SIDES.index(side)  # type: ignore[arg-type]


def modality_columns(modality: str) -> np.ndarray:
    """Column indices (into a 301-wide frame) of one modality, cell-major order."""
    if modality not in _MODALITY_CHANNELS:
        raise UnknownNameError("modality", modality, MODALITIES)
    ch = np.asarray(_MODALITY_CHANNELS[modality])
    return (np.arange(N_CELLS)[:, None] * N_CHANNELS + ch[None, :]).reshape(-1)


def columns_for(
    include: Iterable[str] | None = None, exclude: Iterable[str] | None = None
) -> np.ndarray:
    """Sorted column indices for the chosen modalities.

    Args:
        include: modalities to keep (default: all).
        exclude: modalities to drop (applied after ``include``).
    """
    keep = list(MODALITIES if include is None else include)
    for m in exclude or ():
        if m not in MODALITIES:
            raise UnknownNameError("modality", m, MODALITIES)
        if m in keep:
            keep.remove(m)
    if not keep:
        raise InvalidFrameError(
            "no modality left: keep at least one of force, proximity, acceleration"
        )
    return np.sort(np.concatenate([modality_columns(m) for m in keep]))


def validate_frames(x: np.ndarray, *, width: int = FRAME_WIDTH, name: str = "frames") -> np.ndarray:
    """Check that ``x`` is ``(..., width)`` finite and within [0, 1]; return it as float32.

    Raises:
        ShapeError: last axis is not ``width``.
        InvalidFrameError: NaN/inf or values outside [0, 1].
    """
    arr = np.asarray(x)
    if arr.ndim == 0 or arr.shape[-1] != width:
        raise ShapeError(f"{name}: expected shape (..., {width}), got {arr.shape}")
    if not np.issubdtype(arr.dtype, np.number):
        raise InvalidFrameError(f"{name}: expected numbers, got dtype {arr.dtype}")
    arr = arr.astype(np.float32, copy=False)
    if not np.all(np.isfinite(arr)):
        n = int(np.size(arr) - np.count_nonzero(np.isfinite(arr)))
        raise InvalidFrameError(f"{name}: {n} values are NaN or inf; frames must be finite")
    lo, hi = float(arr.min(initial=0.0)), float(arr.max(initial=0.0))
    if lo < 0.0 or hi > 1.0:
        raise InvalidFrameError(
            f"{name}: values must lie in [0, 1], got range [{lo:.4g}, {hi:.4g}]"
        )
    return arr


def frame_labels() -> Sequence[str]:
    """Human-readable name of each of the 301 columns, e.g. ``c07.ax``."""
    return [f"c{i:02d}.{ch}" for i in range(N_CELLS) for ch in CHANNELS]
