"""Move box (paper, Demonstrations): both arms squeeze the box by its sides, lift it, carry
it to the goal area with the arms synchronised (one motion on each patch at once), set it
down and let go.

Dual-arm manipulation: neither arm can carry the box alone; they hold it only as long as
both press on it.
"""

from __future__ import annotations

import numpy as np

from smi_console.skin.frame import SIDES

from ..goals import Goal
from ..task import Step
from ..view import TaskView

HALF_WIDTH_M = 0.10  # the box's half width along y (scene: 0.24 x 0.20 x 0.18 m)
FINGER_M = 0.010  # a finger's thickness: its outer face is opening + 10 mm from the centre
SQUEEZE_M = 0.03  # the squeeze asked for past the box's face (the IK target leads the
# blocked end effector by up to 3 cm, IKConfig.max_lead_m: that lead is the grip)
HELD_LEAD_M = 0.015  # both targets this far inside their blocked end effectors: held
LIFT_M = 0.05
GOAL_TOL_M = 0.03  # the box's centre within this of the goal, horizontally
OUT = {"left": 1.0, "right": -1.0}  # world y of each side's "out"


class Box:
    name = "box"
    title = "move box"
    scene = "box"
    time_limit_s = 240.0
    bodies = ("box",)
    sites = ("box_goal",)
    joints = ()

    def __init__(self) -> None:
        self._z0: float | None = None

    def steps(self) -> tuple[Step, ...]:
        self._z0 = None
        return (
            Step("up to the box's sides", lambda v: Goal("reach", ee=self._at_faces(v, 0.01), together=True, tolerance_m=0.006)),
            Step("squeeze the box", lambda v: Goal("squeeze", ee=self._at_faces(v, -SQUEEZE_M), together=True, tolerance_m=0.004), done=self._held),
            Step("lift the box", lambda v: Goal("lift", ee=self._shift(v, [0.0, 0.0, LIFT_M]), together=True)),
            Step("carry it to the goal", lambda v: Goal("carry", ee=self._shift(v, self._to_goal(v)), together=True, tolerance_m=0.01)),
            Step("set it down", lambda v: Goal("lower", ee=self._shift(v, [0.0, 0.0, -LIFT_M + 0.005]), together=True, tolerance_m=0.006)),
            # done when both hands are clear of the box (the success test's margin), not when
            # the goal is reached within its tolerance: that could leave a finger on it
            Step("let go", lambda v: Goal("release", ee=self._shift_out(v, 0.04), together=True), done=self._free),
        )  # fmt: skip

    def _at_faces(self, v: TaskView, gap: float) -> tuple:
        """Each end effector with its fingers ``gap`` (m) outside the box's face."""
        c = v.bodies["box"]
        out = []
        for k, s in enumerate(SIDES):
            reach = HALF_WIDTH_M + float(v.gripper[k]) + FINGER_M + gap
            out.append((s, np.array([v.ee[s][0], c[1] + OUT[s] * reach, v.ee[s][2]])))
        return tuple(out)

    def _shift(self, v: TaskView, d) -> tuple:
        return tuple((s, v.ee[s] + np.asarray(d, np.float64)) for s in SIDES)

    def _shift_out(self, v: TaskView, d: float) -> tuple:
        return tuple((s, v.ee[s] + np.array([0.0, OUT[s] * d, 0.0])) for s in SIDES)

    def _to_goal(self, v: TaskView) -> np.ndarray:
        d = v.sites["box_goal"] - v.bodies["box"]
        return np.array([d[0], d[1], 0.0])

    def _held(self, v: TaskView) -> bool:
        """Both arms press on the box: each IK target is well inside its end effector."""
        for s in SIDES:
            push = (v.ee[s][1] - v.targets[s][1]) * OUT[s]
            if push < HELD_LEAD_M:
                return False
        return True

    def success(self, v: TaskView) -> bool:
        box = v.bodies["box"]
        if self._z0 is None:
            self._z0 = float(box[2])
        near = np.linalg.norm(box[:2] - v.sites["box_goal"][:2]) <= GOAL_TOL_M
        down = abs(float(box[2]) - self._z0) < 0.01
        return bool(near and down and self._free(v))

    def _free(self, v: TaskView) -> bool:
        """Both hands' fingers at least 1 cm clear of the box's faces."""
        box = v.bodies["box"]
        return all(
            (v.ee[s][1] - box[1]) * OUT[s] > HALF_WIDTH_M + float(v.gripper[k]) + FINGER_M + 0.01
            for k, s in enumerate(SIDES)
        )

    def failure(self, v: TaskView) -> str | None:
        if v.bodies["box"][2] < 0.5:
            return "the box fell"
        return None
