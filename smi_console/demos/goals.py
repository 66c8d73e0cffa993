"""What a task asks of the robot next: a goal the simulated operator works toward."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from smi_console.control.frames import command_rotation
from smi_console.skin.frame import Side

from .view import TaskView

GripperGoal = Literal["open", "close"]
OPEN_M = 0.038  # a gripper counts as open above this finger opening (travel 0..0.04 m)
CLOSED_M = 0.002  # and as closed (empty) below this one
SQUEEZE_M = 0.015  # closed on an object: the target this far inside the fingers (4.5 N
# per finger at the servo's kp 300 N/m: a firm grip; a person squeezes until it holds)


@dataclass(frozen=True)
class Goal:
    """One step of a task, as the operator pursues it.

    Attributes:
        step: the step's name (shown on the page and in the report).
        ee: per side, the world position the end effector should reach (m).
        tolerance_m: how close counts as there, per axis of the command frame.
        gripper: per side, open or close the gripper.
        base_x: the world x the base should reach (m), driving straight.
        base_tolerance_m: how close counts as there.
        together: move both arms with one motion on both patches (synchronised).
    """

    step: str
    ee: tuple[tuple[Side, np.ndarray], ...] = ()
    tolerance_m: float = 0.012
    gripper: tuple[tuple[Side, GripperGoal], ...] = ()
    base_x: float | None = None
    base_tolerance_m: float = 0.03
    together: bool = False


def gripper_done(view: TaskView, side: Side, goal: GripperGoal) -> bool:
    """Whether the gripper of ``side`` is open, or closed (empty, or on an object)."""
    k = 0 if side == "left" else 1
    now, target = float(view.gripper[k]), float(view.gripper_target[k])
    if goal == "open":
        return now >= OPEN_M
    # empty, squeezing an object, or commanded fully closed (a thin object: its width is
    # then all the squeeze there is)
    return now <= CLOSED_M or target <= now - SQUEEZE_M or target <= 0.0005


def ee_error(view: TaskView, side: Side, target: np.ndarray) -> np.ndarray:
    """``(3,)`` what is left to go, in ``side``'s command frame (m)."""
    return view.to_command_frame(side, np.asarray(target) - view.ee[side])


def rotation_between(start: np.ndarray, end: np.ndarray, side: Side) -> np.ndarray:
    """``(3,)`` the rotation (axis times angle, rad) that turns orientation ``start`` into
    ``end`` (``(3, 3)``, base frame), in ``side``'s angular command axes: the ``wx, wy,
    wz`` that would drive it (:mod:`smi_console.control.frames`)."""
    q, w = np.empty(4), np.empty(3)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(end @ start.T).ravel())
    mujoco.mju_quat2Vel(w, q, 1.0)  # the shorter way round, as the IK measures its lead
    _, a_w = command_rotation(side)
    return a_w.T @ w


def tilt_error(view: TaskView, side: Side) -> np.ndarray:
    """``(3,)`` what is left to turn to bring ``side``'s gripper back to its home
    orientation, in its angular command axes (rad).

    Judged on the orientation the commands have given it (its IK target's, what a misread
    turns): under a contact the gripper tilts with no command, and turning the command
    against that would leave it turned once the contact ends (*Push cart*, seed 3: the
    hand on the item tilted the gripper 18 deg, and a turn back left it 12 deg off). Only
    in part: the IK keeps its target within ``max_lead_rad`` of the gripper, so a contact
    that turns the gripper further drags the target along (docs/demos.md)."""
    return rotation_between(view.target_rot[side], view.home_rot[side], side)


def reached(view: TaskView, goal: Goal) -> bool:
    """Whether every part of ``goal`` holds in ``view``."""
    if any(not gripper_done(view, s, g) for s, g in goal.gripper):
        return False
    if goal.base_x is not None and abs(goal.base_x - view.base[0]) > goal.base_tolerance_m:
        return False
    return all(np.all(np.abs(ee_error(view, s, p)) <= goal.tolerance_m) for s, p in goal.ee)
