"""The task scenes of the paper's demonstrations: what is in them and where it may go.

Each task but ``"none"`` has a scene ``robot_assets/smi_robot/scene_<task>.xml``: the
robot scene plus the task's objects (``SceneConfig(kind="robot", task=...)``).
:func:`task_layout` names a task's free objects, sites, fixtures and the range each
object may be moved in; :func:`nominal_poses` gives the objects' poses as the scene file
places them (where the ``home`` keyframe leaves them); :func:`place_objects` moves every
object within its range, e.g. once per seed, by writing its free joint. The numbers and
their sources are in ``robot_assets/smi_robot/README.md`` ("Task scenes").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from smi_console.errors import check_choice

TaskName = Literal["none", "coffee", "box", "cart"]
TASKS: tuple[TaskName, ...] = ("none", "coffee", "box", "cart")


@dataclass(frozen=True)
class Placement:
    """How far :func:`place_objects` may move an object from its nominal pose: uniform in
    ``±x``, ``±y`` (m, world) and ``±yaw`` (rad, about the vertical through its origin)."""

    x: float = 0.03
    y: float = 0.03
    yaw: float = 0.3


@dataclass(frozen=True)
class TaskObject:
    """A free object of a task scene: body ``name`` with the free joint ``name_free``."""

    name: str
    placement: Placement = Placement()

    @property
    def joint(self) -> str:
        """The object's free joint."""
        return f"{self.name}_free"


@dataclass(frozen=True)
class TaskLayout:
    """What a task scene holds, by MuJoCo name."""

    task: TaskName
    objects: tuple[TaskObject, ...]  # free bodies, the ones place_objects moves
    sites: tuple[str, ...]  # grasp points and goals
    fixtures: tuple[str, ...]  # bodies without a free joint (tables, the machine, its button)
    joints: tuple[str, ...] = ()  # other joints the task reads (the button's)

    @property
    def object_names(self) -> tuple[str, ...]:
        """The free objects' body names."""
        return tuple(o.name for o in self.objects)


_LAYOUTS: dict[str, TaskLayout] = {
    "coffee": TaskLayout(
        "coffee",
        objects=(TaskObject("cup"),),
        sites=("cup_grasp", "spout", "button_top"),
        fixtures=("table", "coffee_machine", "button"),
        joints=("button_joint",),
    ),
    "box": TaskLayout(
        "box",
        # ±1 cm sideways, ±0.05 rad: the box stays clear of the half-open home grippers
        # (25 mm each side at nominal).
        objects=(TaskObject("box", Placement(x=0.03, y=0.01, yaw=0.05)),),
        sites=("box_left", "box_right", "box_goal"),
        fixtures=("table",),
    ),
    "cart": TaskLayout(
        "cart",
        objects=(
            TaskObject("item"),
            TaskObject("cart", Placement(x=0.03, y=0.03, yaw=0.05)),
        ),
        sites=("item_grasp", "cart_bed", "cart_handle_left", "cart_handle_right", "cart_front"),
        fixtures=("side_table",),
        joints=tuple(f"cart_wheel_{w}_joint" for w in ("fl", "fr", "rl", "rr")),
    ),
}


def task_layout(task: str) -> TaskLayout:
    """The layout of ``task`` ("coffee", "box" or "cart").

    Raises:
        UnknownNameError: ``task`` has no scene.
    """
    check_choice("task scene", task, tuple(_LAYOUTS))
    return _LAYOUTS[task]


def nominal_poses(model: mujoco.MjModel, task: str) -> dict[str, np.ndarray]:
    """Each object's nominal pose ``(7,)`` (position, quaternion w x y z): where the scene
    file puts it, which is also where the ``home`` keyframe leaves it."""
    out = {}
    for obj in task_layout(task).objects:
        adr = model.joint(obj.joint).qposadr[0]
        out[obj.name] = model.qpos0[adr : adr + 7].copy()
    return out


def place_objects(
    model: mujoco.MjModel, data: mujoco.MjData, task: str, rng: np.random.Generator
) -> dict[str, np.ndarray]:
    """Move every object of ``task`` to a pose drawn within its :class:`Placement` around
    its nominal pose (at rest), then run ``mj_forward``.

    Call it after a reset to the ``home`` keyframe; draws come from ``rng`` in the
    layout's object order, so a seed gives one placement.

    Returns:
        The pose ``(7,)`` written for each object.
    """
    out = {}
    nominal = nominal_poses(model, task)
    for obj in task_layout(task).objects:
        p = obj.placement
        dx, dy, yaw = rng.uniform(-1.0, 1.0, 3) * (p.x, p.y, p.yaw)
        turn = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
        pose = nominal[obj.name].copy()
        pose[:2] += (dx, dy)
        mujoco.mju_mulQuat(pose[3:], turn, nominal[obj.name][3:])
        jnt = model.joint(obj.joint)
        data.qpos[jnt.qposadr[0] : jnt.qposadr[0] + 7] = pose
        data.qvel[jnt.dofadr[0] : jnt.dofadr[0] + 6] = 0.0
        out[obj.name] = pose
    mujoco.mj_forward(model, data)
    return out
