"""Pseudo-force F_t of a patch from its frame (paper eq. 3).

    F_t = k_f / 3 * sum_i R_i (f_i1 + f_i2 + f_i3) e_z

with f the normalised force channels of cell i, R_i the cell-to-patch rotation and
``k_f`` the scale from frame units to newtons. F_t is in the patch frame and points along
the cell normals (outward) with the magnitude of the pressing force; the force the
operator applies to the patch is ``-F_t``.

The firmware maps a force point's load linearly to ``f / force_range_n`` (no offset), so
the calibrated scale is ``k_f = 3 force_range_n``: :data:`K_F` for the default firmware,
:func:`calibrate_k_f` to fit it from frames with known loads (as one would on hardware).
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from smi_console.errors import ConfigError, ShapeError
from smi_console.skin.firmware import FirmwareConfig
from smi_console.skin.frame import FRAME_WIDTH, N_CELLS, N_CHANNELS, Side
from smi_console.skin.layout import patch_layout

K_F = 3.0 * FirmwareConfig().force_range_n  # N per frame unit (x3 for the mean over points)


def pseudo_force(frame_301: npt.ArrayLike, side: Side, k_f: float = K_F) -> np.ndarray:
    """F_t ``(3,)`` in the patch frame (N) of one ``(301,)`` frame, or ``(..., 3)`` of many.

    Raises:
        ShapeError: the last axis is not 301 wide.
        UnknownNameError: unknown side.
    """
    x = np.asarray(frame_301, dtype=np.float64)
    if x.ndim == 0 or x.shape[-1] != FRAME_WIDTH:
        raise ShapeError(f"pseudo_force: expected shape (..., {FRAME_WIDTH}), got {x.shape}")
    cells = x.reshape(*x.shape[:-1], N_CELLS, N_CHANNELS)
    per_cell = cells[..., 0:3].sum(axis=-1)  # (..., 43)
    normals = patch_layout(side).rotations[:, :, 2]  # R_i e_z, (43, 3)
    return k_f / 3.0 * per_cell @ normals


def calibrate_k_f(frames: npt.ArrayLike, loads_n: npt.ArrayLike, side: Side) -> float:
    """Least-squares ``k_f`` from frames ``(n, 301)`` and the known pressing loads ``(n,)`` (N).

    Raises:
        ShapeError: shapes do not match.
        ConfigError: all loads are zero (nothing to fit).
    """
    f = np.asarray(frames, dtype=np.float64)
    y = np.asarray(loads_n, dtype=np.float64)
    if f.ndim != 2 or f.shape[1] != FRAME_WIDTH or y.shape != (f.shape[0],):
        raise ShapeError(
            f"calibrate_k_f: expected frames (n, {FRAME_WIDTH}) and loads (n,), got {f.shape} and {y.shape}"
        )
    unit = np.linalg.norm(pseudo_force(f, side, k_f=1.0), axis=-1)
    if not np.any(unit > 0):
        raise ConfigError("calibrate_k_f: the frames show no force; press with known loads first")
    return float(unit @ y / (unit @ unit))
