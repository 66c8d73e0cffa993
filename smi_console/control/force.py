"""The pseudo-force magnitude F_t that scales every command (paper eqs. 3 and 10).

The control layer needs ``F_t`` per patch and frame. It evaluates eq. 3 exactly as
:func:`smi_console.skin.pseudo_force.pseudo_force` does, with that module's calibrated
:data:`~smi_console.skin.pseudo_force.K_F` and the layout's ``R_i``, but with the cell
normals cached once (the skin function rebuilds the patch layout on every call: ~120 us
against ~9 us here, twice per 100 Hz tick). Without the skin module, ``k_f`` follows from
the firmware's force range the same way.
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


def _eq3(frame: np.ndarray, side: Side, k_f: float) -> np.ndarray:
    pads = np.asarray(frame, dtype=np.float64)[_FORCE_COLS].reshape(N_CELLS, 3)
    normal_sum = pads.sum(axis=1)  # f1 + f2 + f3 per cell, along the cell z
    return k_f / 3.0 * (normal_sum @ _NORMALS[side])


def _resolve_k_f() -> float:
    try:
        from smi_console.skin.pseudo_force import K_F
    except ImportError:
        return FALLBACK_K_F
    return float(K_F)


K_F_USED = _resolve_k_f()


def pseudo_force_vector(frame: np.ndarray, side: Side) -> np.ndarray:
    """``F_t`` ``(3,)`` (N, patch frame) of one 301-wide patch frame of ``side``."""
    side_index(side)
    frame = np.asarray(frame)
    if frame.shape != (FRAME_WIDTH,):
        raise ShapeError(f"pseudo-force: expected a ({FRAME_WIDTH},) frame, got {frame.shape}")
    return _eq3(frame, side, K_F_USED)


def force_magnitude(frame: np.ndarray, side: Side) -> float:
    """``|F_t|`` (N) of one 301-wide patch frame of ``side``."""
    return float(np.linalg.norm(pseudo_force_vector(frame, side)))
