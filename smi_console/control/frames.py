"""The frame each side's commands are expressed in, and the conversion to base twists.

**Command frame** of the right side: the right patch's axes carried to the right end
effector, that is ``x`` = robot forward, ``y`` = up, ``z`` = out of the robot's right
side (toward an operator standing at the right patch). The motions are defined in the
same axes on the patch (smi_console.sim.motions), so the end effector moves the way the
hand pushes: Torque right moves it forward, Torque forward (up the patch) moves it up,
Torque anticlock unscrews it toward the operator (right-hand rule about ``z``).

The **left side** is the mirror image across the robot's sagittal plane: the same motion
on the left patch (the dataset stores it mirrored, so the classifier names it the same)
makes the left arm do the mirror image of what the right arm would do. Linear velocities
are mirrored with ``M = diag(1, -1, 1)`` (base axes), angular velocities as the
pseudo-vectors they are, ``-M w``.
"""

from __future__ import annotations

import numpy as np

from smi_console.errors import ShapeError
from smi_console.skin.frame import Side, side_index

# columns: command-frame axes in base coordinates (x forward, y left, z up)
R_COMMAND_RIGHT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
MIRROR = np.diag([1.0, -1.0, 1.0])


def command_rotation(side: Side) -> tuple[np.ndarray, np.ndarray]:
    """``(A_v, A_w)``: base-frame linear and angular velocity = ``A_v v_c``, ``A_w w_c``."""
    side_index(side)
    if side == "right":
        return R_COMMAND_RIGHT, R_COMMAND_RIGHT
    return MIRROR @ R_COMMAND_RIGHT, -MIRROR @ R_COMMAND_RIGHT


def twist_in_base(commands: np.ndarray, side: Side) -> np.ndarray:
    """The ``(6,)`` base-frame twist ``[v, w]`` of one side's first six commands."""
    c = np.asarray(commands, dtype=np.float64)
    if c.shape[-1] < 6:
        raise ShapeError(f"commands: expected at least 6 values (vx..wz), got {c.shape}")
    a_v, a_w = command_rotation(side)
    return np.concatenate([a_v @ c[:3], a_w @ c[3:6]])


def twists_in_base(commands: np.ndarray, sides: tuple[Side, ...] = ("left", "right")) -> np.ndarray:
    """``(n_sides, 6)`` base twists from ``(n_sides, 8)`` commands (rows in ``sides`` order)."""
    return np.stack([twist_in_base(commands[k], s) for k, s in enumerate(sides)])
