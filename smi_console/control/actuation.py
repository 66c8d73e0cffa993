"""Commands to the robot's actuators: arm joints by position, grippers, differential drive.

* Arms: the IK's joint targets go to the position actuators ``{side}_act1..6``.
* Grippers: the gripper command is a finger speed (m/s); its integral, clipped to the
  actuator's control range, is the position target of ``{side}_gripper``.
* Wheels: differential drive, each patch drives its own side's wheel: the wheel command
  (rad/s) is the target of the velocity actuator ``{side}_wheel``. Both wheels forward
  drive the base forward; opposite speeds turn it on the spot.
"""

from __future__ import annotations

import mujoco
import numpy as np

from smi_console.errors import ControlError
from smi_console.skin.frame import SIDES

from .mapping import COMMAND_NAMES

GRIPPER = COMMAND_NAMES.index("gripper")
WHEEL = COMMAND_NAMES.index("wheel")


def _actuator(model: mujoco.MjModel, name: str) -> int:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
    if i < 0:
        raise ControlError(f"robot has no actuator {name!r} (robot contract)")
    return i


class RobotActuators:
    """Actuator ids of the robot contract and the gripper/wheel targets.

    Args:
        model: the compiled robot scene.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.arm = np.array([[_actuator(model, f"{s}_act{k}") for k in range(1, 7)] for s in SIDES])
        self.gripper = np.array([_actuator(model, f"{s}_gripper") for s in SIDES])
        self.wheel = np.array([_actuator(model, f"{s}_wheel") for s in SIDES])
        self.gripper_range = model.actuator_ctrlrange[self.gripper].copy()
        self.wheel_range = model.actuator_ctrlrange[self.wheel].copy()
        self.base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")
        gj = [int(model.actuator_trnid[a, 0]) for a in self.gripper]
        self._gripper_qpos = model.jnt_qposadr[gj]
        self._sites: dict[str, int] = {}
        self.gripper_target = np.zeros(2)
        self.wheel_target = np.zeros(2)

    def hold(self, data: mujoco.MjData, arm_q: np.ndarray) -> None:
        """Hold the current pose: arm targets ``arm_q``, grippers where they are, wheels still."""
        data.ctrl[self.arm] = arm_q
        self.gripper_target = np.clip(
            data.qpos[self._gripper_qpos], self.gripper_range[:, 0], self.gripper_range[:, 1]
        )
        data.ctrl[self.gripper] = self.gripper_target
        self.wheel_target = np.zeros(2)
        data.ctrl[self.wheel] = 0.0

    def apply(
        self, data: mujoco.MjData, arm_q: np.ndarray, commands: np.ndarray, dt: float
    ) -> None:
        """Send arm targets ``(2, 6)`` and the gripper/wheel commands of ``(2, 8)`` for ``dt`` s."""
        data.ctrl[self.arm] = arm_q
        g = self.gripper_target + commands[:, GRIPPER] * dt
        self.gripper_target = np.clip(g, self.gripper_range[:, 0], self.gripper_range[:, 1])
        data.ctrl[self.gripper] = self.gripper_target
        self.wheel_target = np.clip(
            commands[:, WHEEL], self.wheel_range[:, 0], self.wheel_range[:, 1]
        )
        data.ctrl[self.wheel] = self.wheel_target

    def base_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """World position and wxyz quaternion of the base body."""
        return data.xpos[self.base].copy(), data.xquat[self.base].copy()

    def site_pose(self, data: mujoco.MjData, name: str) -> tuple[np.ndarray, np.ndarray]:
        """World position and wxyz quaternion of a site."""
        sid = self._sites.get(name)
        if sid is None:
            sid = self._sites[name] = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, data.site_xmat[sid])
        return data.site_xpos[sid].copy(), q
