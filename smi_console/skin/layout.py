"""Geometry of one 43-cell skin patch, as data.

The patch is a flat hexagonal array of cells (rows of 7, 8, 7, 8, 7, 6 cells, centred),
about the size of an open hand. All coordinates are in the *patch frame*: origin at the
patch centre, ``z`` the outward surface normal. The **canonical** frame is the right
patch's: ``x`` points to the robot's front, ``y`` up. The left patch is the geometric
mirror image across the robot's sagittal plane; to keep a right-handed frame its ``x``
points backward (``y`` up, ``z`` outward-left).

Trick 1 of the paper (one classifier for both patches) needs cell ``i`` of the left patch
to be the mirror image of cell ``i`` of the right one. We therefore place the left cells
at ``(-x_i, y_i)`` of their own frame, so the index order is mirrored by construction,
and the three force points of each cell are mirrored too (f2 and f3 swap places
geometrically, see :data:`FORCE_POINT_ANGLES`). Accelerations are reported in the cell
frame; a mirrored motion flips the sign of the cell-x component, so the left patch's
cell-x axis is reported negated (:func:`accel_sign`), which makes a mirrored motion give
the same frame on both patches.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from smi_console.skin.frame import N_CELLS, Side, side_index

ROWS: tuple[int, ...] = (7, 8, 7, 8, 7, 6)
CELL_PITCH_M = 0.024  # centre-to-centre distance of neighbouring cells
CELL_RADIUS_M = 0.0115  # circumradius of the drawn hexagon (leaves a 1 mm gap)
FORCE_POINT_RADIUS_M = 0.0065  # force points sit on a circle around the cell centre
# Angles (rad) of force points 1, 2, 3 on the canonical patch: one up, two below.
FORCE_POINT_ANGLES: tuple[float, float, float] = (np.pi / 2, 7 * np.pi / 6, 11 * np.pi / 6)


def _canonical_centres() -> np.ndarray:
    dy = CELL_PITCH_M * np.sqrt(3.0) / 2.0
    pts = []
    n_rows = len(ROWS)
    for r, n in enumerate(ROWS):
        y = (n_rows - 1) / 2.0 * dy - r * dy  # top row first
        for c in range(n):
            x = (c - (n - 1) / 2.0) * CELL_PITCH_M
            pts.append((x, y, 0.0))
    out = np.asarray(pts, dtype=np.float64)
    assert out.shape == (N_CELLS, 3)
    return out


@dataclass(frozen=True)
class PatchLayout:
    """Cell geometry of one patch in its own patch frame.

    Attributes:
        side: which patch.
        centres: ``(43, 3)`` cell centres (m).
        normals: ``(43, 3)`` outward unit normals.
        rotations: ``(43, 3, 3)`` R_i, cell frame → patch frame (paper eq. 3).
        force_points: ``(43, 3, 3)`` positions of the three force points of each cell.
    """

    side: Side
    centres: np.ndarray = field(repr=False)
    normals: np.ndarray = field(repr=False)
    rotations: np.ndarray = field(repr=False)
    force_points: np.ndarray = field(repr=False)

    @property
    def extent(self) -> tuple[float, float]:
        """Width and height (m) of the cell array, hexagon edges included."""
        span = self.centres.max(axis=0) - self.centres.min(axis=0)
        return float(span[0] + 2 * CELL_RADIUS_M), float(span[1] + 2 * CELL_RADIUS_M)


@lru_cache(maxsize=2)
def patch_layout(side: Side) -> PatchLayout:
    """The layout of the ``left`` or ``right`` patch (cell ``i`` mirrors cell ``i``).

    Built once per side and shared: the arrays are read-only.
    """
    side_index(side)  # validates
    sx = -1.0 if side == "left" else 1.0
    centres = _canonical_centres() * np.array([sx, 1.0, 1.0])
    normals = np.tile(np.array([0.0, 0.0, 1.0]), (N_CELLS, 1))
    rotations = np.tile(np.eye(3), (N_CELLS, 1, 1))
    ang = np.asarray(FORCE_POINT_ANGLES)
    offs = FORCE_POINT_RADIUS_M * np.stack([sx * np.cos(ang), np.sin(ang), np.zeros(3)], axis=-1)
    force_points = centres[:, None, :] + offs[None, :, :]
    for a in (centres, normals, rotations, force_points):
        a.setflags(write=False)
    return PatchLayout(side, centres, normals, rotations, force_points)


def accel_sign(side: Side) -> np.ndarray:
    """Sign applied to the (x, y, z) cell-frame acceleration of ``side`` before output."""
    side_index(side)
    return np.array([-1.0, 1.0, 1.0]) if side == "left" else np.ones(3)


def neighbours(layout: PatchLayout, *, tol: float = 1e-6) -> list[tuple[int, ...]]:
    """Indices of the (up to six) touching neighbours of every cell."""
    d = np.linalg.norm(layout.centres[:, None, :2] - layout.centres[None, :, :2], axis=-1)
    hit = np.abs(d - CELL_PITCH_M) < CELL_PITCH_M * 0.05 + tol
    return [tuple(np.flatnonzero(row)) for row in hit]
