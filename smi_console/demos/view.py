"""What the simulated operator sees of the task: the robot's and the objects' state."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from smi_console.control.frames import command_rotation
from smi_console.control.snapshot import Snapshot
from smi_console.sim.rotation import matrix_from_quat
from smi_console.skin.frame import SIDES, Side


@dataclass(frozen=True)
class TaskView:
    """The task's state at one tick, as a person watching the robot would judge it.

    Attributes:
        t: simulated time (s).
        ee: side -> world position of the end effector (m).
        targets: side -> world position of its IK target (m): where the commands have
            taken it; it runs ahead of ``ee`` where an arm pushes against something.
        gripper: ``(2,)`` finger openings now (m, left, right; 0 = closed).
        gripper_target: ``(2,)`` the gripper position targets the commands integrate (m).
        base: world position of the base (m).
        base_yaw: heading of the base (rad, world z).
        bodies: body name -> world position (m) of each task body the view tracks.
        sites: site name -> world position (m).
        joints: joint name -> position (m or rad).
        target_rot: side -> ``(3, 3)`` orientation of its IK target in the base frame:
            the turn the commands have given the gripper, which it follows within a few
            degrees in free space.
        home_rot: side -> ``(3, 3)`` the end effector's orientation at the robot's
            ``home`` keyframe in the base frame: the one the operator keeps the grippers at.
    """

    t: float
    ee: dict[Side, np.ndarray]
    targets: dict[Side, np.ndarray]
    gripper: np.ndarray
    gripper_target: np.ndarray
    base: np.ndarray
    base_yaw: float
    bodies: dict[str, np.ndarray]
    sites: dict[str, np.ndarray]
    joints: dict[str, float]
    target_rot: dict[Side, np.ndarray]
    home_rot: dict[Side, np.ndarray]

    def to_command_frame(self, side: Side, world: np.ndarray) -> np.ndarray:
        """A world displacement expressed in ``side``'s command frame (x forward, y up,
        z out of that side; :mod:`smi_console.control.frames`)."""
        c, s = np.cos(self.base_yaw), np.sin(self.base_yaw)
        to_base = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        a_v, _ = command_rotation(side)
        return a_v.T @ (to_base @ np.asarray(world, np.float64))


def home_orientations(model: mujoco.MjModel) -> dict[Side, np.ndarray]:
    """Each end effector's orientation in the base frame at the model's ``home``
    keyframe (at the model's default pose where it has none)."""
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key >= 0:
        mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_forward(model, data)
    base = data.xmat[model.body("base").id].reshape(3, 3)
    return {s: base.T @ data.site_xmat[model.site(f"{s}_ee").id].reshape(3, 3) for s in SIDES}


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


class Observer:
    """Builds :class:`TaskView` from the live loop's snapshot and the scene's data.

    Args:
        model: the scene's model.
        bodies: task bodies to track.
        sites: task sites to track.
        joints: task joints to read.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        bodies: tuple[str, ...] = (),
        sites: tuple[str, ...] = (),
        joints: tuple[str, ...] = (),
    ) -> None:
        self._bodies = {n: model.body(n).id for n in bodies}
        self._sites = {n: model.site(n).id for n in sites}
        self._joints = {n: int(model.joint(n).qposadr[0]) for n in joints}
        self._fingers = [int(model.joint(f"{s}_gripper_joint").qposadr[0]) for s in SIDES]
        self._home = home_orientations(model)

    def __call__(self, snap: Snapshot, data: mujoco.MjData) -> TaskView:
        """The view at ``snap``'s tick (``data``: the scene's data at that tick)."""
        to_base = matrix_from_quat(snap.base[1]).T
        return TaskView(
            t=snap.t,
            ee={s: np.array(snap.ee[s][0]) for s in SIDES},
            targets={s: np.array(snap.targets[s][0]) for s in SIDES},
            gripper=np.array([data.qpos[a] for a in self._fingers]),
            gripper_target=np.array(snap.gripper),
            base=np.array(snap.base[0]),
            base_yaw=_yaw(np.asarray(snap.base[1])),
            bodies={n: data.xpos[i].copy() for n, i in self._bodies.items()},
            sites={n: data.site_xpos[i].copy() for n, i in self._sites.items()},
            joints={n: float(data.qpos[a]) for n, a in self._joints.items()},
            target_rot={s: to_base @ matrix_from_quat(snap.targets[s][1]) for s in SIDES},
            home_rot=self._home,
        )
