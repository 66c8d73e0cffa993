"""Which geom pairs the IK keeps apart, and how close they are."""

from __future__ import annotations

import mink
import mujoco
import numpy as np

from .ik_model import ArmModel


def collision_pairs(
    arms: ArmModel, data: mujoco.MjData, keep_from: float
) -> list[tuple[list[str], list[str]]]:
    """Geom pairs for :class:`mink.CollisionAvoidanceLimit`.

    The upper arm and everything beyond it is checked against the other arm; the forearm
    and everything beyond it against the torso and base. Pairs already closer than
    ``keep_from`` (m) in ``data`` (the start pose) are left out: they are neighbours by
    construction (a shoulder on its mount), not something to avoid.
    """
    model = arms.model
    gid = {
        n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
        for names in (*arms.arm_geoms.values(), arms.body_geoms)
        for n in names
    }

    def from_depth(side: str, depth: int) -> list[str]:
        pairs = zip(arms.arm_geoms[side], arms.arm_geom_depth[side], strict=True)
        return [n for n, k in pairs if k >= depth]

    candidates: list[tuple[str, str]] = []
    if len(arms.sides) == 2:
        a, b = arms.sides
        candidates += [(x, y) for x in from_depth(a, 1) for y in from_depth(b, 1)]
    for s in arms.sides:
        candidates += [(x, y) for x in from_depth(s, 2) for y in arms.body_geoms]
    fromto = np.zeros(6)
    out = []
    for x, y in candidates:
        if mujoco.mj_geomDistance(model, data, gid[x], gid[y], keep_from, fromto) >= keep_from:
            out.append(([x], [y]))
    return out


def min_distance(model: mujoco.MjModel, data: mujoco.MjData, limits: list[mink.Limit]) -> float:
    """Smallest distance (m) between the pairs of the collision limits in ``limits``."""
    best = np.inf
    fromto = np.zeros(6)
    for lim in limits:
        if isinstance(lim, mink.CollisionAvoidanceLimit):
            for g1, g2 in lim.geom_id_pairs:
                best = min(best, mujoco.mj_geomDistance(model, data, g1, g2, 1.0, fromto))
    return float(best)
