"""Push cart (paper, Demonstrations): the right arm picks the item from the side table and
places it on the cart; both arms grasp the cart's handle grips; the base drives forward
and pushes the cart past the goal line.

Mobile manipulation: the wheels are driven through the skin too (Push on both patches).
"""

from __future__ import annotations

import numpy as np

from smi_console.skin.frame import SIDES

from ..goals import Goal
from ..task import Step, above
from ..view import TaskView

CLEAR_Z_M = 0.97  # carry height over the handle's crossbar (0.87 m) with the 8 cm item
BED_Z_M = 0.65  # the cart's bed top (scene)
ITEM_HALF_M = 0.04  # the item's half height
BEHIND_M = 0.07  # before grasping a grip, the end effector this far in front of it
# Each finger stands 12.4 mm from the centre on the 25 mm grip (scene_cart.xml). Below
# GRIP_MIN_M the grip has slid out and the fingers close on nothing; above GRIP_MAX_M a
# misread opened the gripper. The operator then takes hold again (Step.holds).
GRIP_MIN_M = 0.006
GRIP_MAX_M = 0.020


class Cart:
    name = "cart"
    title = "push cart"
    scene = "cart"
    time_limit_s = 300.0
    bodies = ("item", "cart")
    sites = (
        "item_grasp",
        "cart_bed",
        "cart_handle_left",
        "cart_handle_right",
        "cart_front",
        "goal_line",
    )
    joints = ()

    def steps(self) -> tuple[Step, ...]:
        def at(side: str, p: np.ndarray, **kw) -> Goal:
            return Goal("move", ee=((side, p),), **kw)

        return (
            Step("open the right gripper", lambda v: Goal("open", gripper=(("right", "open"),))),
            Step("over the item", lambda v: at("right", above(v.sites["item_grasp"], 0.08), tolerance_m=0.008)),
            Step("down to the item", lambda v: at("right", v.sites["item_grasp"], tolerance_m=0.008)),
            Step("grasp the item", lambda v: Goal("grasp", gripper=(("right", "close"),))),
            Step("lift the item", lambda v: at("right", np.array([*v.ee["right"][:2], CLEAR_Z_M]))),
            Step("over the cart", lambda v: at("right", self._over_bed(v))),
            Step("down onto the cart", lambda v: at("right", self._on_bed(v), tolerance_m=0.008)),
            Step("let go of the item", lambda v: Goal("release", gripper=(("right", "open"),))),
            Step("clear of the item", lambda v: at("right", above(v.ee["right"], 0.12))),
            Step("open both grippers", lambda v: Goal("open", gripper=(("left", "open"), ("right", "open")))),
            Step("in front of the grips", lambda v: Goal("approach", ee=self._grips(v, BEHIND_M), together=True, tolerance_m=0.008)),
            Step("onto the grips", lambda v: Goal("onto", ee=self._grips(v, 0.0), together=True, tolerance_m=0.006)),
            Step("grasp the grips", lambda v: Goal("grasp", gripper=(("left", "close"), ("right", "close")))),
            Step("push the cart", lambda v: Goal("push", base_x=float(v.base[0] + self._to_line(v) + 0.05)), done=self._past, holds=self._on_grips, redo_from="open both grippers"),
        )  # fmt: skip

    def _over_bed(self, v: TaskView) -> np.ndarray:
        held = v.bodies["item"] - v.ee["right"]
        bed = v.sites["cart_bed"] + np.array([0.0, -0.05, 0.0])
        return np.array([bed[0] - held[0], bed[1] - held[1], v.ee["right"][2]])

    def _on_bed(self, v: TaskView) -> np.ndarray:
        held = v.bodies["item"] - v.ee["right"]
        z = BED_Z_M + ITEM_HALF_M + 0.004 - held[2]
        return np.array([v.ee["right"][0], v.ee["right"][1], z])

    def _grips(self, v: TaskView, ahead: float) -> tuple:
        return tuple((s, v.sites[f"cart_handle_{s}"] + np.array([ahead, 0.0, 0.0])) for s in SIDES)

    def _to_line(self, v: TaskView) -> float:
        return float(v.sites["goal_line"][0] - v.sites["cart_front"][0])

    def _on_grips(self, v: TaskView) -> bool:
        """Both grippers closed on their grips: the fingers stand the grip's width apart,
        give or take (not shut on nothing, not opened by a misread)."""
        return bool(np.all((v.gripper > GRIP_MIN_M) & (v.gripper < GRIP_MAX_M)))

    def _past(self, v: TaskView) -> bool:
        return self._to_line(v) <= 0.0

    def _item_on_cart(self, v: TaskView) -> bool:
        d = v.bodies["item"] - v.sites["cart_bed"]
        return bool(abs(d[0]) < 0.24 and abs(d[1]) < 0.19 and 0.0 < d[2] < 0.08)

    def success(self, v: TaskView) -> bool:
        return self._past(v) and self._item_on_cart(v)

    def failure(self, v: TaskView) -> str | None:
        if v.bodies["item"][2] < 0.4:
            return "the item fell"
        return None
