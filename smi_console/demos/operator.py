"""The simulated operator: it watches the task, picks a contact motion, performs it with
the simulated hand and lets go when the robot got there, or when it does something else.

It acts only through the skin. It knows the mapping as a trained user does (which motion
on which patch moves what, from ``mapping.toml``), not the classifier's output: it judges
by what the robot does. One motion at a time: the largest remaining error first (the
grippers, then the base, then a gripper turned away from its home orientation, then the
end effectors' axes), held until the remaining error is what the robot will still travel
in the operator's reaction time, then released. Orientation is never a task's goal: the
operator keeps the grippers at their home orientation, and turns one back (a Grab
motion) when a misread command has turned it by more than ``tilt_deg``.

The numbers of :class:`OperatorConfig` are assumptions (no source measures how people
teleoperate through this skin); the reaction time is of the order of a simple visual
reaction time, 0.2–0.3 s (Welford, *Reaction Times*, 1980) plus the robot's visible lag.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from smi_console.control.mapping import COMMAND_NAMES, MappingConfig
from smi_console.skin.frame import SIDES, Side

from .goals import Goal, ee_error, gripper_done, rotation_between, tilt_error
from .view import TaskView

ActionKind = Literal["ee", "tilt", "gripper", "base"]  # tilt: turn a gripper back
WX = COMMAND_NAMES.index("wx")  # the first angular command: a tilt action's is WX + axis
Verdict = Literal["go", "done", "wrong", "stuck", "timeout", "lost"]  # lost: the step's
# precondition failed (a grip slipped), the operator starts the step over (task.Step)


@dataclass(frozen=True)
class OperatorConfig:
    """How the simulated operator works (assumptions, see the module docstring).

    Attributes:
        profile: the hand's operator profile (:mod:`smi_console.sim.operators`).
        force: force level of the motions (1 = the profile's nominal force).
        lead_s: lets go this long before the target at the robot's current speed.
        judge_after_s: how long it waits for the robot to respond before judging.
        wrong_m: a move this far the wrong way (or off the axis) makes it let go.
        stuck_s: lets go if the robot has not moved the right way this long after
            ``judge_after_s`` (the motion was not recognised).
        settle_s: waits this long after letting go before deciding again.
        max_motion_s: the longest it holds one motion.
        fine_m: moves shorter than this get a lighter touch, in proportion ...
        fine_force: ... down to this force level (a lighter press moves the robot slower:
            eq. 9 scales with F_t).
        lost_after_s: how long a step's precondition (``Step.holds``) must have failed
            before the operator takes hold again: its reaction time and telling a slip
            from the fingers' flex under load (they spread for ~0.5 s as a push starts on
            *Push cart* and close again on the grip).
        tilt_deg: a gripper turned this far from its home orientation is turned back
            before the arm moves on (a tilt plain to see: at 15 deg the fingertips, 15.5 cm
            from the wrist joint in robot.xml, move 4 cm); it counts as back within half
            of it.
    """

    profile: str = "alice"
    force: float = 1.0
    lead_s: float = 0.3
    judge_after_s: float = 1.6
    wrong_m: float = 0.008
    stuck_s: float = 2.0
    settle_s: float = 0.6
    max_motion_s: float = 10.0
    fine_m: float = 0.05
    fine_force: float = 0.4
    lost_after_s: float = 1.0
    tilt_deg: float = 15.0


@dataclass(frozen=True)
class Action:
    """One contact motion the operator performs (on one patch, or on both at once: then
    each patch its own motion, e.g. both arms sideways is out on one and in on the other).
    """

    sides: tuple[Side, ...]
    motions: tuple[str, ...]  # class slug per side
    kind: ActionKind
    command: int  # index in COMMAND_NAMES the motions drive
    signs: tuple[float, ...]  # per side, +1 or -1: the direction of that command wanted

    @property
    def motion(self) -> str:
        """The motion (of the first side; the report's name for the action)."""
        return self.motions[0]


def _motion(mapping: MappingConfig, command: str, sign: float) -> str:
    i = COMMAND_NAMES.index(command)
    return mapping.positive[i] if sign > 0 else mapping.negative[i]


class SimulatedOperator:
    """Decides the next :class:`Action` for a :class:`Goal` (see the module docstring)."""

    def __init__(self, mapping: MappingConfig, config: OperatorConfig = OperatorConfig()) -> None:  # noqa: B008
        self.mapping = mapping
        self.config = config

    def decide(self, view: TaskView, goal: Goal) -> Action | None:
        """The motion that reduces what is left of ``goal`` most; ``None`` when reached."""
        m = self.mapping
        for side, want in goal.gripper:
            if not gripper_done(view, side, want):
                sign = 1.0 if want == "open" else -1.0
                i = COMMAND_NAMES.index("gripper")
                return Action((side,), (_motion(m, "gripper", sign),), "gripper", i, (sign,))
        if goal.base_x is not None:
            left = goal.base_x - float(view.base[0])
            if abs(left) > goal.base_tolerance_m:
                sign = float(np.sign(left))
                motion = _motion(m, "wheel", sign)
                i = COMMAND_NAMES.index("wheel")
                return Action(SIDES, (motion, motion), "base", i, (sign, sign))
        if not goal.ee:
            return None
        tilt = self._tilt(view, tuple(s for s, _ in goal.ee))
        if tilt is not None:
            return tilt
        errors = {s: ee_error(view, s, p) for s, p in goal.ee}
        side, axis = max(
            ((s, int(np.argmax(np.abs(e)))) for s, e in errors.items()),
            key=lambda sa: abs(errors[sa[0]][sa[1]]),
        )
        if abs(errors[side][axis]) <= goal.tolerance_m:
            return None
        if goal.together:  # every arm that has to go along this axis, at once
            sides = tuple(s for s, e in errors.items() if abs(e[axis]) > goal.tolerance_m)
        else:
            sides = (side,)
        signs = tuple(float(np.sign(errors[s][axis])) for s in sides)
        command = COMMAND_NAMES[axis]
        motions = tuple(_motion(m, command, g) for g in signs)
        return Action(sides, motions, "ee", axis, signs)

    def _tilt(self, view: TaskView, sides: tuple[Side, ...]) -> Action | None:
        """The Grab motion that turns the most tilted of ``sides``' grippers back toward
        its home orientation, about its largest axis; ``None`` if none is past
        ``tilt_deg``."""
        tilts = {s: tilt_error(view, s) for s in sides}
        side = max(tilts, key=lambda s: float(np.linalg.norm(tilts[s])))
        if np.degrees(np.linalg.norm(tilts[side])) <= self.config.tilt_deg:
            return None
        axis = int(np.argmax(np.abs(tilts[side])))
        sign = float(np.sign(tilts[side][axis]))
        command = COMMAND_NAMES[WX + axis]
        return Action((side,), (_motion(self.mapping, command, sign),), "tilt", WX + axis, (sign,))

    def touch(self, view: TaskView, goal: Goal | None, action: Action) -> float:
        """The force level for ``action``: lighter for a short move (a person eases off for
        fine positioning), 1 for the grippers and the base."""
        cfg = self.config
        if action.kind != "ee" or goal is None:
            return 1.0
        targets = dict(goal.ee)
        left = max(abs(ee_error(view, s, targets[s])[action.command]) for s in action.sides)
        return float(np.clip(left / cfg.fine_m, cfg.fine_force, 1.0))


@dataclass
class Attempt:
    """One action being performed: what the operator watches until it lets go.

    Args:
        action: what is performed.
        goal: the goal it serves.
        start: the view when the hand touched.
        config: the operator's habits.
    """

    action: Action
    goal: Goal
    start: TaskView
    config: OperatorConfig
    _track: list[tuple[float, float, float]] = field(default_factory=list)  # t, along, off

    def _measure(self, view: TaskView) -> tuple[float, float, float]:
        """(remaining error along the action's direction, progress made, off-axis move),
        the worst side's where the action moves both."""
        a = self.action
        if a.kind == "gripper":
            k = 0 if a.sides[0] == "left" else 1
            moved = float(view.gripper[k] - self.start.gripper[k]) * a.signs[0]
            return 0.0, moved, 0.0
        if a.kind == "tilt":
            side, sign, axis = a.sides[0], a.signs[0], a.command - WX
            e = tilt_error(view, side)
            d = rotation_between(self.start.target_rot[side], view.target_rot[side], side)
            return (
                float(e[axis] * sign),
                float(d[axis] * sign),
                float(np.linalg.norm(np.delete(d, axis))),
            )
        if a.kind == "base":
            assert self.goal.base_x is not None
            left = (self.goal.base_x - float(view.base[0])) * a.signs[0]
            moved = float(view.base[0] - self.start.base[0]) * a.signs[0]
            return left, moved, 0.0
        lefts, moves, offs = [], [], []
        targets = dict(self.goal.ee)
        for s, sign in zip(a.sides, a.signs, strict=True):
            e = ee_error(view, s, targets[s])
            d = view.to_command_frame(s, view.ee[s] - self.start.ee[s])
            lefts.append(e[a.command] * sign)
            moves.append(d[a.command] * sign)
            offs.append(float(np.linalg.norm(np.delete(d, a.command))))
        return float(max(lefts)), float(min(moves)), float(max(offs))

    def watch(self, view: TaskView) -> Verdict:
        """What the operator does at this tick: keep going, or let go (and why)."""
        cfg, a = self.config, self.action
        left, moved, off = self._measure(view)
        elapsed = view.t - self.start.t
        self._track.append((view.t, moved, off))
        if a.kind == "gripper":
            want = "open" if a.signs[0] > 0 else "close"
            if gripper_done(view, a.sides[0], want):
                return "done"
        else:
            speed = self._speed()
            tol = {
                "ee": self.goal.tolerance_m,
                "tilt": float(np.radians(cfg.tilt_deg)),
                "base": self.goal.base_tolerance_m,
            }[a.kind]
            if left <= max(0.5 * tol, speed * cfg.lead_s):
                return "done"
        if elapsed > cfg.max_motion_s:
            return "timeout"
        if elapsed > cfg.judge_after_s:
            wrong = {
                "ee": cfg.wrong_m,
                "tilt": 0.5 * float(np.radians(cfg.tilt_deg)),
                "base": 2.5 * cfg.wrong_m,
                "gripper": 0.004,
            }[a.kind]
            if moved < -wrong or off > 1.5 * wrong:
                return "wrong"
            if self._stalled(view.t, elapsed):
                return "stuck"
        return "go"

    def _speed(self) -> float:
        """How fast the robot has lately been making progress (m/s, over 0.2 s)."""
        if len(self._track) < 2:
            return 0.0
        t1, m1, _ = self._track[-1]
        for t0, m0, _ in reversed(self._track):
            if t1 - t0 >= 0.2:
                return max(0.0, (m1 - m0) / (t1 - t0))
        return 0.0

    def _stalled(self, t: float, elapsed: float) -> bool:
        """No progress worth the name over the last ``stuck_s`` seconds."""
        if elapsed < self.config.judge_after_s + self.config.stuck_s:
            return False
        window = [m for tt, m, _ in self._track if tt >= t - self.config.stuck_s]
        need = {"base": 0.01, "tilt": float(np.radians(1.0))}.get(self.action.kind, 0.002)
        return (max(window) - min(window)) < need if window else True
