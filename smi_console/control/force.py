"""The pseudo-force magnitude F_t that scales every command (paper eqs. 3 and 10).

The control layer needs one number per patch and frame: ``|F_t|`` in newtons. It comes
from :func:`smi_console.skin.pseudo_force.pseudo_force` when the skin package provides
it; otherwise from the same equation evaluated here on the frame's force channels with
flat cells (``R_i`` = identity, all normals along the patch ``z``) and
:data:`FALLBACK_K_F`.
"""

from __future__ import annotations

import numpy as np

from smi_console.errors import ShapeError
from smi_console.skin.firmware import FirmwareConfig
from smi_console.skin.frame import FRAME_WIDTH, N_CELLS, N_CHANNELS, SIDES, Side, side_index
from smi_console.skin.layout import patch_layout

# Frame units -> newtons when the skin package has no calibrated K_F: a pad reads
# f / force_range_n, so k_f / 3 = force_range_n turns the summed frame values into newtons.
FALLBACK_K_F = 3.0 * FirmwareConfig().force_range_n

_FORCE_COLS = (np.arange(N_CELLS)[:, None] * N_CHANNELS + np.arange(3)[None, :]).reshape(-1)


_NORMALS = {s: np.ascontiguousarray(patch_layout(s).rotations[:, :, 2]) for s in SIDES}


def _fallback_pseudo_force(frame: np.ndarray, side: Side, k_f: float) -> np.ndarray:
    pads = np.asarray(frame, dtype=np.float64)[_FORCE_COLS].reshape(N_CELLS, 3)
    normal_sum = pads.sum(axis=1)  # f1 + f2 + f3 per cell, along the cell z
    return k_f / 3.0 * (normal_sum @ _NORMALS[side])


def _resolve():
    try:
        from smi_console.skin.pseudo_force import K_F, pseudo_force
    except ImportError:
        return _fallback_pseudo_force, FALLBACK_K_F
    return pseudo_force, K_F


_PSEUDO_FORCE, K_F_USED = _resolve()


def pseudo_force_vector(frame: np.ndarray, side: Side) -> np.ndarray:
    """``F_t`` ``(3,)`` (N, patch frame) of one 301-wide patch frame of ``side``."""
    side_index(side)
    frame = np.asarray(frame)
    if frame.shape != (FRAME_WIDTH,):
        raise ShapeError(f"pseudo-force: expected a ({FRAME_WIDTH},) frame, got {frame.shape}")
    return np.asarray(_PSEUDO_FORCE(frame, side, K_F_USED), dtype=np.float64)


def force_magnitude(frame: np.ndarray, side: Side) -> float:
    """``|F_t|`` (N) of one 301-wide patch frame of ``side``."""
    return float(np.linalg.norm(pseudo_force_vector(frame, side)))


def uses_skin_pseudo_force() -> bool:
    """Whether F_t comes from the skin package (True) or from the local fallback."""
    return _PSEUDO_FORCE is not _fallback_pseudo_force
