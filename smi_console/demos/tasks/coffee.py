"""Make coffee (paper, Demonstrations): the right arm picks the cup from the table and
places it at the centre of the machine's spout; the left arm presses the small button on top of the machine.

Precise manipulation: the cup (65 mm) goes between fingers that open to 90 mm, and its
centre must end within 10 mm of the spout's axis (``spout_tolerance`` in the scene).
"""

from __future__ import annotations

import numpy as np

from ..goals import Goal
from ..task import Step, above
from ..view import TaskView

LIFT_M = 0.08  # carry height of the cup's centre above where it stood (m)
# Taking the cup again under the spout (a release dragged it off): lift it only this much
# (the spout's underside is 6 cm above the cup's rim, scene_coffee.xml) ...
LIFT_UNDER_M = 0.01
NEAR_SPOUT_M = 0.06  # ... when its centre is within this of the spout, horizontally
RETAKE_FROM = "down to the cup"  # the step the operator takes the cup again from
# The closed fingers' lowest corner relative to the end-effector site (m, world, at the
# home orientation: the fingers point 23 degrees below forward; robot.xml).
FINGER_EDGE_M = np.array([0.017, 0.0, -0.0236])
PRESS_TRAVEL_M = 0.004  # the button counts as pressed (scene's button_press_travel)
SPOUT_TOL_M = 0.01  # the cup's centre within this of the spout (scene's spout_tolerance)


class Coffee:
    name = "coffee"
    title = "make coffee"
    scene = "coffee"
    time_limit_s = 240.0
    bodies = ("cup",)
    sites = ("cup_grasp", "spout", "button_top")
    joints = ("button_joint",)

    def __init__(self) -> None:
        self._pressed_with_cup = False

    def steps(self) -> tuple[Step, ...]:
        self._pressed_with_cup = False
        return (
            Step("open the right gripper", lambda v: Goal("open", gripper=(("right", "open"),))),
            Step("above the cup", lambda v: Goal("above", ee=(("right", above(v.sites["cup_grasp"], LIFT_M)),), tolerance_m=0.008)),
            Step(RETAKE_FROM, lambda v: Goal("down", ee=(("right", v.sites["cup_grasp"]),), tolerance_m=0.008)),
            Step("grasp the cup", lambda v: Goal("grasp", gripper=(("right", "close"),))),
            Step("lift the cup", lambda v: Goal("lift", ee=(("right", above(v.ee["right"], self._lift(v))),))),
            Step("over the spout", lambda v: Goal("over", ee=(("right", self._over_spout(v)),), tolerance_m=0.004)),
            Step("down onto the tray", lambda v: Goal("place", ee=(("right", self._at_spout(v)),), tolerance_m=0.005)),
            Step("let go of the cup", lambda v: Goal("release", gripper=(("right", "open"),))),
            # From here on the cup must stay at the spout; when it does not (the release
            # dragged it off), the operator takes it again where it stands (RETAKE_FROM).
            # Back out from under the spout (up would hit it), the open fingers either side of the cup:
            Step("clear of the cup", lambda v: Goal("clear", ee=(("right", v.ee["right"] - [0.08, 0.0, 0.0]),)), holds=self.cup_at_spout, redo_from=RETAKE_FROM),
            Step("close the left gripper", lambda v: Goal("paddle", gripper=(("left", "close"),)), holds=self.cup_at_spout, redo_from=RETAKE_FROM),
            Step("above the button", lambda v: Goal("above button", ee=(("left", self._before_button(v, 0.03)),), tolerance_m=0.004), holds=self.cup_at_spout, redo_from=RETAKE_FROM),
            Step("press the button", lambda v: Goal("press", ee=(("left", self._before_button(v, -0.008)),), tolerance_m=0.007), done=self._pressed, holds=self.cup_at_spout, redo_from=RETAKE_FROM),
        )  # fmt: skip

    def _off_spout(self, v: TaskView) -> float:
        """The cup's centre from the spout's axis, horizontally (m)."""
        return float(np.linalg.norm(v.bodies["cup"][:2] - v.sites["spout"][:2]))

    def _lift(self, v: TaskView) -> float:
        """How high to lift the cup: to carry it, or, under the spout, just off the tray."""
        return LIFT_UNDER_M if self._off_spout(v) < NEAR_SPOUT_M else LIFT_M

    def _cup_offset(self, v: TaskView) -> np.ndarray:
        """Where the cup's centre is relative to the end effector (held: constant)."""
        return v.bodies["cup"] - v.ee["right"]

    def _over_spout(self, v: TaskView) -> np.ndarray:
        target = v.sites["spout"] - self._cup_offset(v)
        return np.array([target[0], target[1], v.ee["right"][2]])

    def _at_spout(self, v: TaskView) -> np.ndarray:
        return v.sites["spout"] - self._cup_offset(v) + np.array([0.0, 0.0, 0.003])

    def _before_button(self, v: TaskView, gap: float) -> np.ndarray:
        """The left end effector with its fingers' lower edge ``gap`` (m) above the
        button's cap (negative: pressed in)."""
        return v.sites["button_top"] - FINGER_EDGE_M + np.array([0.0, 0.0, gap])

    def _pressed(self, v: TaskView) -> bool:
        return v.joints["button_joint"] >= PRESS_TRAVEL_M

    def cup_at_spout(self, v: TaskView) -> bool:
        return bool(
            self._off_spout(v) <= SPOUT_TOL_M and v.bodies["cup"][2] < v.sites["spout"][2] + 0.01
        )

    def success(self, v: TaskView) -> bool:
        if self._pressed(v) and self.cup_at_spout(v):
            self._pressed_with_cup = True
        return self._pressed_with_cup

    def failure(self, v: TaskView) -> str | None:
        if v.bodies["cup"][2] < 0.5:
            return "the cup fell off the table"
        return None
