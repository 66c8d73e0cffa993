"""The simulated patches as a frame source: two operator hands perform motions live.

:func:`build_teleop_scene` builds the robot scene (or a task scene of the paper's
demonstrations) with one hand per patch (a right hand for the right patch, its mirror
image for the left), and :class:`SimSource` plays injected motions with them, one 10 ms
frame at a time, while the robot drives around.
Each injection is a :class:`~smi_console.sim.performance.Performance`, the generator's
own: the same program, tremor and force loop, mirrored for the left patch by the same
:func:`~smi_console.sim.performance.to_world`. Only the patch frame differs: the patch's
rest frame (its surface, not the mount under the foam; settled under gravity, the sag
under the hand ignored, as in the generator) carried by the *current* pose of the patch mount
(the operator walks with the robot). Between injections a hand is parked away from the
robot.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import mujoco
import numpy as np

from smi_console.errors import check_choice
from smi_console.sim import names
from smi_console.sim.hand import Hand, HandProfile, Posture, attach_hand
from smi_console.sim.motions import get_motion
from smi_console.sim.mounting import aim_pose
from smi_console.sim.operators import OPERATOR_NAMES, MotionParams, get_operator
from smi_console.sim.performance import FRAME_S, Performance, Schedule, to_world
from smi_console.sim.scene import Scene, SceneConfig, build_spec
from smi_console.sim.supports import settle_supports
from smi_console.skin.frame import FRAME_SHAPE, SIDES, Side
from smi_console.skin.layout import patch_layout

from .base import Injection, SourceFrame, SourceStatus
from .intents import Inject, Poke, SourceIntent, StopInject

PARK = {"left": np.array([0.0, 1.5, 2.0]), "right": np.array([0.0, -1.5, 2.0])}
POKE_S = 0.6  # length of a poke (s)
POKE_N = 3.0  # fingertip force of a poke (N)


def hand_name(side: Side) -> str:
    """Name prefix of the hand that operates ``side``'s patch."""
    return f"{side}_hand"


def build_robot_scene(support: str = "elastomer", seed: int = 0, task: str = "none") -> Scene:
    """The robot scene without operator hands (for sources other than the simulation).

    Args:
        support: the patches' support.
        seed: sensor-noise seed.
        task: "none", or the demonstration whose objects the scene holds ("coffee", "box",
            "cart"; :mod:`smi_console.sim.task_scenes`).
    """
    config = SceneConfig(kind="robot", support=support, seed=seed, task=task)  # type: ignore[arg-type]
    return Scene(config, build_spec(config))


def build_teleop_scene(
    support: str = "elastomer",
    hand: HandProfile | None = None,
    seed: int = 0,
    task: str = "none",
) -> Scene:
    """The robot scene with one operator hand per patch (compiled).

    Args:
        support: the patches' support.
        hand: the operator hands' sizes and gains.
        seed: sensor-noise seed.
        task: "none", or the demonstration whose objects the scene holds ("coffee", "box",
            "cart"; :mod:`smi_console.sim.task_scenes`).
    """
    config = SceneConfig(kind="robot", support=support, seed=seed, task=task)  # type: ignore[arg-type]
    spec = build_spec(config)
    for side in SIDES:
        attach_hand(spec, hand or HandProfile(), mirror=side == "left", name=hand_name(side))
    return Scene(config, spec)


@dataclass
class _Play:
    """One motion being played on one patch."""

    motion: str
    performance: Performance
    start: float  # loop time at which it started (s)
    end: float  # loop time at which the hand is released (inf: hold)
    cell: int | None = None  # the poked cell, for a poke


class SimSource:
    """Frame source over a scene built by :func:`build_teleop_scene`.

    Args:
        scene: the scene (the live loop steps it; this source only moves the hands).
        seed: seed of the per-injection variation of the operator.
        operator: whose habits an injection plays when it names no operator (or names
            this one): a built-in name or an operator file; "default": the first
            built-in operator.
    """

    def __init__(self, scene: Scene, seed: int = 0, operator: str = "default") -> None:
        self.scene = scene
        self.operator = get_operator(OPERATOR_NAMES[0] if operator == "default" else operator)
        self.sides: tuple[Side, ...] = scene.sides
        self.hands = {s: Hand(scene.model, hand_name(s)) for s in self.sides}
        self._mount = {
            s: mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_BODY, names.patch_mount(s))
            for s in self.sides
        }
        self._rest = {s: self._rest_offset(s) for s in self.sides}
        self._rng = np.random.default_rng(seed)
        self._play: dict[str, _Play | None] = dict.fromkeys(self.sides)
        self._touch = np.zeros(2)

    # -- injection ---------------------------------------------------------------------
    def handle(self, intent: SourceIntent, t: float) -> bool:
        """Start (Inject, Poke) or end (StopInject) motions; other intents are not ours."""
        if isinstance(intent, StopInject):
            for side in self.sides:
                self._release(side)
            return True
        if isinstance(intent, Inject):
            get_motion(intent.motion)
            own = intent.operator in ("default", self.operator.name)
            profile = self.operator if own else get_operator(intent.operator)
            end = float("inf") if intent.hold else t + float(intent.duration_s)
            for side in intent.sides:
                check_choice("patch side", side, self.sides)
            # One draw for both hands (the same gesture), each hand with its own habits.
            state = self._rng.bit_generator.state
            drawn = {}
            for side in intent.sides:
                self._rng.bit_generator.state = state
                params = profile.draw(self._rng, side)
                drawn[side] = replace(params, force=params.force * float(intent.force))
            for side in intent.sides:
                self.play(side, Schedule(intent.motion, drawn[side]), self._rng, t, end)
            return True
        if isinstance(intent, Poke):
            check_choice("patch side", intent.side, self.sides)
            centre = patch_layout("right").centres[int(intent.cell)]  # canonical frame
            params = MotionParams(force=POKE_N, offset=(float(centre[0]), float(centre[1])))
            schedule = Schedule("poke", params)
            self.play(intent.side, schedule, self._rng, t, t + POKE_S, cell=int(intent.cell))
            return True
        return False

    def play(
        self,
        side: Side,
        schedule: Schedule,
        rng: np.random.Generator,
        t: float,
        end: float = float("inf"),
        *,
        cell: int | None = None,
    ) -> None:
        """Start performing ``schedule`` on ``side``'s patch at loop time ``t``, until
        ``end`` (the generator's :class:`~smi_console.sim.performance.Performance`, its
        tremor drawn from ``rng``)."""
        check_choice("patch side", side, self.sides)
        perf = Performance(schedule, rng)
        self._play[side] = _Play(schedule.target, perf, t, end, cell)
        patch = self._patch_frame(side)
        pos, quat, cmd = to_world(side, patch, perf.start(0))
        lift = patch[1] @ np.array([0.0, 0.0, 0.01])
        self.hands[side].place(self.scene.data, pos + lift, quat, cmd.posture)

    def _release(self, side: str) -> None:
        self._play[side] = None
        park = np.array([1.0, 0.0, 0.0, 0.0])
        self.hands[side].place(self.scene.data, PARK[side], park, Posture.flat())

    def reset(self) -> None:
        """Park both hands."""
        for side in self.sides:
            self._release(side)

    # -- per tick ----------------------------------------------------------------------
    def _rest_offset(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """The frame the operator aims at, at rest, in the mount's frame: where the
        generator's performer takes it after a reset (the support settled under gravity,
        no hand load; the actual surface with the designed turn, ``aim_pose``)."""
        m = self.scene.model
        d = mujoco.MjData(m)
        home = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, names.HOME_KEY)
        if home >= 0:
            mujoco.mj_resetDataKeyframe(m, d, home)
        settle_supports(m, d, self.sides)
        b = self._mount[side]
        site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, names.patch_site(side))
        rot_m = d.xmat[b].reshape(3, 3)
        pos = rot_m.T @ (d.site_xpos[site] - d.xpos[b])
        actual = (pos, rot_m.T @ d.site_xmat[site].reshape(3, 3))
        return aim_pose(actual, self.scene.mounting[side])  # type: ignore[index]

    def _patch_frame(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """World pose of the patch's rest frame now (it moves with the robot)."""
        b = self._mount[side]
        d = self.scene.data
        rot_m = d.xmat[b].reshape(3, 3)
        off_pos, off_rot = self._rest[side]
        return d.xpos[b] + rot_m @ off_pos, rot_m @ off_rot

    def begin(self, t: float) -> None:
        """Move each hand for the frame starting at loop time ``t``."""
        data = self.scene.data
        for k, side in enumerate(SIDES):
            if side not in self.sides:
                continue
            force = float(self._touch[k])  # measured at the end of the last tick (read)
            play = self._play[side]
            if play is None:
                continue
            if t >= play.end:
                self._release(side)
                continue
            frame = int(round((t - play.start) / FRAME_S))
            cmd = play.performance.step(frame, force)
            pos, quat, local = to_world(side, self._patch_frame(side), cmd)
            self.hands[side].set_target(data, pos, quat)
            self.hands[side].set_posture(data, local.posture)

    def read(self, t: float) -> SourceFrame:
        """Both patches' frame for the tick that just ended, with the true pad forces."""
        data = self.scene.data
        out = np.zeros(FRAME_SHAPE, np.float32)
        for k, side in enumerate(SIDES):
            if side in self.sides:
                readout = self.scene.readout(side)
                raw = readout.raw(data)  # = readout.frame(data), keeping the pad forces
                out[k] = readout.firmware.process(raw.force, raw.distance, raw.accel)
                self._touch[k] = float(np.sum(raw.force))
        valid = (SIDES[0] in self.sides, SIDES[1] in self.sides)
        return SourceFrame(out, valid, stamp=t, contact_force=self._touch.copy())

    def contact_force(self) -> np.ndarray:
        """``(2,)`` true total pad force per patch at the end of the last tick (N)."""
        return self._touch.copy()

    def status(self) -> SourceStatus:
        """The simulation, and what each hand is doing (``injecting`` is ``None`` when
        both are parked)."""
        active = {
            s: Injection(p.motion, p.start, p.end if np.isfinite(p.end) else None, poke=p.cell)
            for s, p in self._play.items()
            if p is not None
        }
        return SourceStatus(
            kind="sim",
            name=f"simulation ({self.scene.config.support} support)",
            can_inject=True,
            injecting=active or None,
        )

    def close(self) -> None:
        """Nothing to release (the loop owns the scene)."""
