"""One performance of a schedule, frame by frame: the command, tremor and force loop.

The generator (:class:`~smi_console.sim.performer.Performer`) and the console's live hands
(:class:`~smi_console.sources.sim.SimSource`) both play a :class:`Performance`:
each 10 ms frame it gives the hand command in the canonical patch frame, with the
operator's tremor and the force loop's pressing depth applied, and :func:`to_world` puts
it on a patch (mirrored for the left one). So a live injection presses exactly like a
generated trajectory; only where the patch frame comes from differs (a bench at rest, or
the robot's moving mount).

**Trick 2** (paper, section II-D: *"Set the initial state of the trajectory to be in the
middle of a randomly-selected contact motion, from which the target contact motion is
executed"*): a :class:`Schedule` with a prior motion starts in the prior's full swing; at
the onset the operator goes straight into the target from the prior's contact:

* from a contact motion, the hand blends from where the prior left it into the target's
  landing pose (:attr:`Motion.land`) over ``transition`` seconds
  (:func:`change_seconds`). With the same grip it slides, and the target's
  distinguishing action (moment, pull, push ramp, stroke, drag) is applied from the
  onset: the sticking palm or fingertips feel the new load at once. With another grip the
  hand re-shapes, lifting by up to :data:`REGRIP_LIFT_M`, and the action begins when the
  new grip holds, at the end of the blend: a shear or a pull needs a contact to act
  through. The force loop keeps pressing while both motions press.
* from no-touch (the hand is in the air), the hand reaches to the target's start over
  :meth:`Schedule.reach_s` and performs the target's own approach: it acts when it lands.

:attr:`Schedule.action_frame` is the frame at which the target's action begins; the
generator stores it as ``action_step``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from smi_console.errors import ConfigError
from smi_console.sim.hand import Posture
from smi_console.sim.motions import HandCommand, Motion, get_motion, mirror_command, poke, smooth
from smi_console.sim.operators import DRIFT_RMS_M, MotionParams
from smi_console.sim.rotation import quat_from_rotvec
from smi_console.skin.frame import Side

FRAME_S = 0.01  # one skin frame (100 Hz)
# Assumptions (marked in docs/motions.md): how far the hand lifts while it re-shapes from
# one grip to another on the patch, and the mean speed of a reach through the air (of the
# order of the 0.5-1 m/s peak speeds of point-to-point arm movements; Flash & Hogan 1985).
REGRIP_LIFT_M = 0.008
# Seconds of the change from the prior's contact into the target's (assumptions): the same
# grip only slides (a torque into another torque: the hand stays flat, the moment turns);
# a change of the fingers' posture with the palm staying where it is (on the patch for a
# flat hand or a heel, off it for a grip, a fingertip or a hook) is quick; the palm
# landing or lifting off (about 4 cm) while the fingers re-shape takes longer: a few
# hundred milliseconds, as the closing of a grasp does.
SAME_GRIP_S = (0.1, 0.15)
FINGERS_ONLY_S = (0.1, 0.15)
PALM_CHANGE_S = (0.15, 0.25)
_PALM_ON: frozenset[str] = frozenset({"flat", "heel"})
REACH_SPEED_M_S = 0.5
MIN_REACH_S = 0.15  # assumption: even a short reach (a hand hovering 2-3 cm away) takes
# about as long as a quick re-grip

#: The console's cell poke as a motion (not one of the 17 classes).
POKE = Motion("poke", poke, (0.15, 0.6), 0.15, "point")


def motion_of(slug: str) -> Motion:
    """The motion ``slug`` (one of the 17 classes, or ``"poke"``)."""
    return POKE if slug == "poke" else get_motion(slug)


def change_seconds(prior: str, target: str) -> tuple[float, float]:
    """``(min, max)`` seconds the hand takes from the contact of ``prior`` into ``target``."""
    a, b = get_motion(prior).grip, get_motion(target).grip
    if a == b or "none" in (a, b):
        return SAME_GRIP_S
    return FINGERS_ONLY_S if (a in _PALM_ON) == (b in _PALM_ON) else PALM_CHANGE_S


@dataclass(frozen=True)
class ForceLoop:
    """Integral force controller on the pressing depth of the hand's target."""

    # Depth rate per newton of force error (m / (N s)). Stable on the stiffest support: the
    # hand's soft contacts on PLA are ~24 kN/m (estimated from ~0.5 mm under a 12 N palm),
    # so gain * 10 ms * k must stay below 2 (measured: at 0.02 the hand chattered at 50 Hz
    # above ~23 N on PLA). On the elastomer (~5 kN/m in series, estimated) that is a
    # bandwidth of ~5 Hz, the order of a person's force control (an assumption).
    gain: float = 0.006
    stiffness_guess: float = 2500.0  # N/m, only to pre-load the depth at a warm start
    max_depth: float = 0.05  # m, the target never goes deeper below the surface
    release: float = 0.85  # per-frame decay of the depth when force control is off


@dataclass(frozen=True)
class Schedule:
    """What one trajectory performs.

    Attributes:
        target: class slug of the labelled motion (or ``"poke"``, without a prior).
        params: the target motion's trial parameters.
        prior: slug of the motion in progress at the start (trick 2), or ``None``.
        prior_params: the prior motion's parameters (defaults to ``params``).
        prior_start: program time (s) of the prior at the first frame.
        onset: frame at which the operator leaves the prior for the target (0 without a
            prior).
        transition: seconds of the blend from a prior contact into the target's posture.
    """

    target: str
    params: MotionParams
    prior: str | None = None
    prior_params: MotionParams | None = None
    prior_start: float = 1.5
    onset: int = 0
    transition: float = 0.15

    def __post_init__(self) -> None:
        motion_of(self.target)
        if self.prior is not None:
            if self.target == "poke":
                raise ConfigError("a poke has no prior motion")
            get_motion(self.prior)
        if self.onset < 0 or (self.prior is None and self.onset != 0):
            raise ConfigError("Schedule.onset must be >= 0, and 0 when there is no prior motion")
        if self.transition <= 0:
            raise ConfigError(f"Schedule.transition must be > 0 s, got {self.transition}")

    @property
    def motion(self) -> Motion:
        """The target motion."""
        return motion_of(self.target)

    @property
    def from_contact(self) -> bool:
        """Whether the target is entered from a prior contact (else from the air)."""
        return self.prior is not None and get_motion(self.prior).contact

    @property
    def regrip(self) -> bool:
        """Whether the hand must take another grip before the target can act."""
        if not self.from_contact:
            return False
        assert self.prior is not None
        return self.motion.contact and self.motion.grip != get_motion(self.prior).grip

    def prior_command(self, frame: int) -> HandCommand:
        """The prior's canonical command at ``frame`` (before the onset)."""
        assert self.prior is not None
        t = self.prior_start + frame * FRAME_S
        return get_motion(self.prior).program(t, self.prior_params or self.params)

    def reach_s(self) -> float:
        """Seconds the hand takes from the prior's last pose (in the air) to the target's
        start (:data:`REACH_SPEED_M_S`, at least :data:`MIN_REACH_S`)."""
        if self.prior is None:
            return 0.0
        start = self.motion.program(0.0, self.params).pos
        d = float(np.linalg.norm(self.prior_command(self.onset - 1).pos - start))
        return max(MIN_REACH_S, d / REACH_SPEED_M_S)

    @property
    def action_frame(self) -> int:
        """Frame at which the target's distinguishing action begins.

        Without a prior, the landing; from a prior contact, the onset with the same grip
        and the end of the re-grip otherwise; from the air, the onset plus the reach plus
        the target's own approach.
        """
        land = self.motion.land_s(self.params)
        if self.prior is None:
            return int(round(land / FRAME_S))
        if self.from_contact:
            return self.onset + (int(round(self.transition / FRAME_S)) if self.regrip else 0)
        return self.onset + int(round((self.reach_s() + land) / FRAME_S))


def _blend(a: HandCommand, b: HandCommand, s: float, lift: float) -> HandCommand:
    """``a`` moving into ``b`` (``s`` from 0 to 1), lifted by up to ``lift`` mid-way."""
    pa, pb = a.posture, b.posture
    posture = Posture(
        (1 - s) * np.asarray(pa.flex) + s * np.asarray(pb.flex),
        (1 - s) * np.asarray(pa.curl) + s * np.asarray(pb.curl),
        (1 - s) * pa.thumb_abd + s * pb.thumb_abd,
    )
    pos = (1 - s) * a.pos + s * b.pos + np.array([0.0, 0.0, lift * np.sin(np.pi * s)])
    if b.force is None:
        force = None  # the target is position controlled (or in the air): release
    elif a.force is None:
        force = s * b.force  # the press builds up as the hand arrives
    else:
        force = (1 - s) * a.force + s * b.force  # pressing on through the change
    return HandCommand(pos, (1 - s) * a.rotvec + s * b.rotvec, posture, force)


class Performance:
    """Plays one :class:`Schedule`, frame by frame.

    The tremor is drawn from ``rng`` here: per axis a sinusoid of ``params.tremor`` rms
    within 0.5 Hz of ``params.tremor_hz`` (the axes' spread is an assumption; physiological
    tremor,
    :data:`~smi_console.sim.operators.TREMOR_FREQ_RANGE_HZ`), plus a 0.2-0.6 Hz drift of
    :data:`~smi_console.sim.operators.DRIFT_RMS_M` rms. Along the normal the contact
    resists it: against the elastomer's 6 kN/m, 36 um rms is about 0.2 N, 1-2 % of a
    press, the order of the force fluctuation of a steady isometric press.

    Args:
        schedule: what to perform.
        rng: the trial's generator (tremor draws).
        loop: force controller settings.
    """

    def __init__(
        self, schedule: Schedule, rng: np.random.Generator, loop: ForceLoop = ForceLoop()
    ) -> None:
        self.schedule = schedule
        self.loop = loop
        self._freqs = schedule.params.tremor_hz + rng.uniform(-0.5, 0.5, 3)
        self._phases = rng.uniform(0, 2 * np.pi, 3)
        self._slow = rng.uniform(0.2, 0.6, 3)
        # What the schedule implies, once: command() runs every frame (live loop included).
        self._target = schedule.motion
        self._from_contact = schedule.from_contact
        self._regrip = schedule.regrip
        self._reach = schedule.reach_s()
        self.depth = 0.0
        self._frozen: HandCommand | None = None
        self._last: HandCommand | None = None
        #: the force-loop target and the force it measured at the last step (N); NaN
        #: while not force controlled.
        self.force_now: tuple[float, float] = (np.nan, np.nan)

    def command(self, frame: int) -> HandCommand:
        """The canonical command at ``frame`` (negative: warm-up), before tremor and depth."""
        sch = self.schedule
        t = frame * FRAME_S
        target, p = self._target, sch.params
        if sch.prior is None:
            return target.program(max(t, 0.0), p)
        if frame < sch.onset:
            return sch.prior_command(frame)
        if self._frozen is None:
            self._frozen = self._last or sch.prior_command(sch.onset - 1)
        tau = t - sch.onset * FRAME_S
        if self._from_contact:
            # A re-grip holds the target at its landing until the new grip holds.
            acting = tau - sch.transition if self._regrip else tau
            cmd = target.program(target.land_s(p) + max(acting, 0.0), p)
            s = smooth(tau, 0.0, sch.transition)
            if s >= 1.0:
                return cmd
            return _blend(self._frozen, cmd, s, REGRIP_LIFT_M if self._regrip else 0.0)
        if tau >= self._reach:  # from the air: the target's own approach from its start
            return target.program(tau - self._reach, p)
        s = smooth(tau, 0.0, self._reach)
        return _blend(self._frozen, target.program(0.0, p), s, 0.0)

    def start(self, frame: int) -> HandCommand:
        """The command to place the hand at before ``frame``; pre-loads the pressing depth."""
        cmd = self.command(frame)
        self.depth = cmd.force / self.loop.stiffness_guess if cmd.force else 0.0
        return cmd

    def step(self, frame: int, measured_force: float) -> HandCommand:
        """The command to apply for ``frame``: tremor added, pressing depth closed on
        ``measured_force`` (the total pad load now, N), canonical patch frame."""
        cmd = self.command(frame)
        self._last = cmd
        if cmd.force is not None:
            self.force_now = (cmd.force, measured_force)
            err = cmd.force - measured_force
            depth = self.depth + self.loop.gain * err * FRAME_S
            self.depth = float(np.clip(depth, -0.01, self.loop.max_depth))
        else:
            self.force_now = (np.nan, np.nan)
            self.depth *= self.loop.release
        t = frame * FRAME_S
        tremor = self.schedule.params.tremor
        jitter = tremor * np.sqrt(2) * np.sin(2 * np.pi * self._freqs * t + self._phases)
        jitter += DRIFT_RMS_M * np.sqrt(2) * np.sin(2 * np.pi * self._slow * t + 2 * self._phases)
        return cmd._replace(pos=cmd.pos + jitter - np.array([0.0, 0.0, self.depth]))


def to_world(
    side: Side, patch: tuple[np.ndarray, np.ndarray], cmd: HandCommand
) -> tuple[np.ndarray, np.ndarray, HandCommand]:
    """World position, quaternion and the side's command of a canonical ``cmd``.

    Args:
        side: the patch; the left one performs the mirror image.
        patch: world ``(pos (3,), rot (3, 3))`` of the patch frame.
        cmd: canonical command.
    """
    if side == "left":
        cmd = mirror_command(cmd)
    pos, rot = patch
    q_patch, q = np.empty(4), np.empty(4)
    mujoco.mju_mat2Quat(q_patch, np.ascontiguousarray(rot).reshape(-1))
    mujoco.mju_mulQuat(q, q_patch, quat_from_rotvec(cmd.rotvec))
    return pos + rot @ cmd.pos, q, cmd
