"""The performer: runs hand programs on a scene and records the patch frames.

Each 10 ms frame the performer evaluates the active program, mirrors it for the left
patch, adds tremor, closes the force loop and moves the hand's mocap target; the scene
then steps the physics and the skin model produces the frame. Pressing is force
controlled: an integral loop on the total pad normal force *measured by the readout*
moves the target deeper or shallower, so the same command gives the same force on a
soft or a rigid support.

Trick 2 (a trajectory starts in the middle of another motion) is a :class:`Schedule`
with a prior motion: the prior runs from a time inside its "middle" window, and at the
onset the hand blends within ``transition`` seconds from wherever the prior left it into
the start of the target motion.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import mujoco
import numpy as np

from smi_console.errors import ConfigError
from smi_console.sim.hand import Hand, HandProfile, Posture, attach_hand
from smi_console.sim.motions import HandCommand, get_motion, mirror_command, smooth
from smi_console.sim.operators import MotionParams
from smi_console.skin.frame import FRAME_WIDTH, Side

if TYPE_CHECKING:
    from smi_console.sim.scene import Scene, SceneConfig


def performer_scene(
    config: SceneConfig, profile: HandProfile = HandProfile(), *, hand_side: Side | None = None
) -> Scene:
    """A :class:`~smi_console.sim.scene.Scene` from ``config`` with the operator hand attached.

    The hand is a left hand (the mirror image) when it works on the left patch, so the
    left patch sees the mirror image of what the right one sees.

    Args:
        config: the scene (bench or robot).
        profile: the operator's hand.
        hand_side: the patch the hand will work on; default ``config.side`` for a bench,
            ``"right"`` for the robot.

    Fingertips that land between the force pads rest on the cover plate; that load
    reaches the cell's three force points (the readout shares it as a cover on three
    supports would), so only a contact on the rim outside every cell goes unsensed.
    """
    from smi_console.sim.scene import Scene, build_spec

    spec = build_spec(config)
    if hand_side is None:
        hand_side = config.side if config.kind == "bench" else "right"
    attach_hand(spec, profile, mirror=hand_side == "left")
    return Scene(config, spec)


# Share of the tremor along the patch normal: force tremor while pressing is a few percent
# of the force, while the hand's in-plane jitter is larger.
_NORMAL_TREMOR = 0.2


class SceneLike(Protocol):
    """What the performer needs from :class:`smi_console.sim.scene.Scene`."""

    model: mujoco.MjModel
    data: mujoco.MjData

    def reset(self) -> None: ...
    def step_frame(self, before_step=None) -> dict[str, np.ndarray]: ...
    def patch_pose(self, side: str) -> tuple[np.ndarray, np.ndarray]: ...
    def readout(self, side: str): ...


@dataclass(frozen=True)
class ForceLoop:
    """Integral force controller on the pressing depth of the hand's target."""

    gain: float = 0.02  # depth rate per newton of force error (m / (N s))
    stiffness_guess: float = 2500.0  # N/m, only to pre-load the depth at a warm start
    max_depth: float = 0.05  # m, the target never goes deeper below the surface
    release: float = 0.85  # per-frame decay of the depth when force control is off


@dataclass(frozen=True)
class Schedule:
    """What one trajectory performs.

    Attributes:
        target: class slug of the labelled motion.
        params: the target motion's trial parameters.
        prior: slug of the motion in progress at the start (trick 2), or ``None``.
        prior_params: the prior motion's parameters (defaults to ``params``).
        prior_start: program time (s) of the prior at the first frame.
        onset: frame at which the target motion starts (0 without a prior).
        transition: seconds of the blend from the prior into the target.
    """

    target: str
    params: MotionParams
    prior: str | None = None
    prior_params: MotionParams | None = None
    prior_start: float = 1.5
    onset: int = 0
    transition: float = 0.3

    def __post_init__(self) -> None:
        get_motion(self.target)
        if self.prior is not None:
            get_motion(self.prior)
        if self.onset < 0 or (self.prior is None and self.onset != 0):
            raise ConfigError("Schedule.onset must be >= 0, and 0 when there is no prior motion")


@dataclass
class _State:
    depth: float = 0.0
    frozen: HandCommand | None = None


def _quat(rotvec: np.ndarray) -> np.ndarray:
    q = np.empty(4)
    angle = float(np.linalg.norm(rotvec))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])
    mujoco.mju_axisAngle2Quat(q, rotvec / angle, angle)
    return q


def _blend(a: HandCommand, b: HandCommand, s: float) -> HandCommand:
    lift = np.array([0.0, 0.0, 0.02 * np.sin(np.pi * s)])
    pa, pb = a.posture, b.posture
    posture = Posture(
        (1 - s) * np.asarray(pa.flex) + s * np.asarray(pb.flex),
        (1 - s) * np.asarray(pa.curl) + s * np.asarray(pb.curl),
        (1 - s) * pa.thumb_abd + s * pb.thumb_abd,
    )
    pos = (1 - s) * a.pos + s * b.pos + lift
    return HandCommand(pos, (1 - s) * a.rotvec + s * b.rotvec, posture, None)


class Performer:
    """Performs schedules with one hand on one patch of a scene.

    Args:
        scene: a compiled scene whose spec went through
            :func:`~smi_console.sim.hand.attach_hand` (mirrored for the left patch).
        side: the patch to perform on.
        hand: the handle of that hand (default: the hand named ``hand``).
        force_loop: force controller settings.
    """

    def __init__(
        self,
        scene: SceneLike,
        side: Side,
        hand: Hand | None = None,
        force_loop: ForceLoop = ForceLoop(),
    ) -> None:
        self.scene = scene
        self.side = side
        self.hand = hand or Hand(scene.model)
        self.loop = force_loop
        self._state = _State()
        self._force_now = (np.nan, np.nan)
        #: ``(steps, 2)`` per recorded frame of the last run: the force-loop target and the
        #: force it measured before that frame (N); NaN while not force controlled.
        self.force_log = np.zeros((0, 2))

    def command_at(self, schedule: Schedule, frame: int, state: _State) -> HandCommand:
        """The canonical command of ``schedule`` at ``frame`` (negative: warm-up)."""
        t = frame / 100.0
        target = get_motion(schedule.target).program
        if schedule.prior is None:
            return target(max(t, 0.0), schedule.params)
        t_on = schedule.onset / 100.0
        if t < t_on:
            prior = get_motion(schedule.prior).program
            return prior(schedule.prior_start + t, schedule.prior_params or schedule.params)
        if state.frozen is None:
            state.frozen = self._last_applied
        s = smooth(t - t_on, 0.0, schedule.transition)
        start = target(0.0, schedule.params)
        if s >= 1.0:
            return target(t - t_on - schedule.transition, schedule.params)
        return _blend(state.frozen, start, s)

    def measured_force(self) -> float:
        """Total normal force on the patch's pads now (N), as the readout measures it."""
        return float(np.sum(self.scene.readout(self.side).pad_forces(self.scene.data)))

    def perform(
        self, schedule: Schedule, rng: np.random.Generator, steps: int = 375, warmup: int = 40
    ) -> np.ndarray:
        """Run ``schedule`` and return the ``(steps, 301)`` frames of the patch.

        The scene is reset first; ``warmup`` frames run (unrecorded) before frame 0 so a
        trajectory starting mid-motion starts from a settled, already-pressing hand.
        """
        scene, data = self.scene, self.scene.data
        scene.reset()
        self._pose = scene.patch_pose(self.side)  # at rest: the target ignores the sagging patch
        self._state = state = _State()
        p = schedule.params
        freqs = rng.uniform(6.0, 11.0, (3, 1))
        phases = rng.uniform(0, 2 * np.pi, (3, 1))
        slow = rng.uniform(0.2, 0.6, (3, 1))
        first = self._world(self.command_at(schedule, -warmup, state))
        lift = self._pose[1] @ np.array([0.0, 0.0, 0.01])
        self.hand.place(data, first[0] + lift, first[1], first[2].posture)
        if first[2].force:
            state.depth = first[2].force / self.loop.stiffness_guess
        mujoco.mj_forward(scene.model, data)
        out = np.empty((steps, FRAME_WIDTH), np.float32)
        self.force_log = np.full((steps, 2), np.nan)
        for k in range(-warmup, steps):
            cmd = self.command_at(schedule, k, state)
            t = k / 100.0
            jitter = p.tremor * np.sin(2 * np.pi * freqs[:, 0] * t + phases[:, 0]) * np.sqrt(2)
            jitter += 0.5 * p.tremor * np.sin(2 * np.pi * slow[:, 0] * t + 2 * phases[:, 0])
            jitter[2] *= _NORMAL_TREMOR
            self._apply(cmd, jitter)
            frames = scene.step_frame()
            if k >= 0:
                out[k] = frames[self.side]
                self.force_log[k] = self._force_now
        return out

    def _world(self, cmd: HandCommand) -> tuple[np.ndarray, np.ndarray, HandCommand]:
        if self.side == "left":
            cmd = mirror_command(cmd)
        pos, rot = self._pose
        q_patch = np.empty(4)
        mujoco.mju_mat2Quat(q_patch, np.ascontiguousarray(rot).reshape(-1))
        q = np.empty(4)
        mujoco.mju_mulQuat(q, q_patch, _quat(cmd.rotvec))
        return pos + rot @ cmd.pos, q, cmd

    def _apply(self, cmd: HandCommand, jitter: np.ndarray) -> None:
        st = self._state
        self._last_applied = cmd
        if cmd.force is not None:
            measured = self.measured_force()
            self._force_now = (cmd.force, measured)
            err = cmd.force - measured
            st.depth = float(
                np.clip(st.depth + self.loop.gain * err * 0.01, -0.01, self.loop.max_depth)
            )
        else:
            self._force_now = (np.nan, np.nan)
            st.depth *= self.loop.release
        shifted = cmd.pos + jitter - np.array([0.0, 0.0, st.depth])
        pos, quat, local = self._world(HandCommand(shifted, cmd.rotvec, cmd.posture, cmd.force))
        self.hand.set_target(self.scene.data, pos, quat)
        self.hand.set_posture(self.scene.data, local.posture)
