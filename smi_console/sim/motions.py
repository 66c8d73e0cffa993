"""The 17 contact motions as hand programs in the canonical (right) patch frame.

A program maps time since the motion started (s) and the trial's
:class:`~smi_console.sim.operators.MotionParams` to a :class:`HandCommand`: where the hand
frame should be relative to the patch frame, its finger posture, and the normal force to
hold (``None`` = position control). The programs say only what the operator *does*;
every signal comes out of the physics and the sensor model. The left patch performs the
mirror image (:func:`mirror_command`). docs/motions.md describes each motion.

Directions in the canonical patch frame (right patch: ``x`` robot-forward, ``y`` up, ``z``
out of the patch): left = ``-x``, right = ``+x``, forward = ``+y``, backward = ``-y``;
clock = clockwise as seen looking at the patch (a negative rotation about ``z``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.errors import UnknownNameError
from smi_console.sim.hand import Posture
from smi_console.sim.operators import MotionParams

_MIRROR = np.array([-1.0, 1.0, 1.0])
DIRECTIONS: dict[str, np.ndarray] = {
    "left": np.array([-1.0, 0.0]),
    "right": np.array([1.0, 0.0]),
    "forward": np.array([0.0, 1.0]),
    "backward": np.array([0.0, -1.0]),
}
TWISTS: dict[str, float] = {"clock": -1.0, "anticlock": 1.0}


class HandCommand(NamedTuple):
    """What the operator's arm and fingers aim for at one instant (canonical patch frame).

    Attributes:
        pos: ``(3,)`` hand-frame origin (palm contact plane centre); ``z`` = height above
            the patch surface (m). In force mode the performer adds the pressing depth.
        rotvec: ``(3,)`` hand orientation relative to the patch frame (axis x angle, rad).
        posture: finger joint targets.
        force: total normal force to hold (N), or ``None`` for position control.
    """

    pos: np.ndarray
    rotvec: np.ndarray
    posture: Posture
    force: float | None


Program = Callable[[float, MotionParams], HandCommand]
# How the hand meets the patch: a change of grip between two motions needs the hand to
# re-shape (and lift a little); the same grip only slides.
Grip = Literal["flat", "grip", "point", "heel", "hook", "none"]


@dataclass(frozen=True)
class Motion:
    """One registered contact motion.

    Attributes:
        slug: class slug (see :mod:`smi_console.classes`).
        program: the hand program.
        middle: ``(t0, t1)`` program times during which the motion is in full swing; a
            trick-2 trajectory that starts "in the middle" of it starts in this window.
        land: program time (s, at speed 1) at which the hand, coming from its hover
            height, lands and the distinguishing action begins (the moment, the pull, the
            push ramp, the first stroke, the drag). A motion entered from another contact
            motion (trick 2) is entered at this time, so it acts from the first frame.
        grip: how the hand meets the patch (see :data:`Grip`).
        contact: whether the motion touches the patch once in full swing.
    """

    slug: str
    program: Program
    middle: tuple[float, float]
    land: float
    grip: Grip
    contact: bool = True

    def land_s(self, params: MotionParams) -> float:
        """Seconds from the program's start to the landing for a trial (speed applied)."""
        return self.land / params.speed


def smooth(t: float, t0: float, duration: float) -> float:
    """Smoothstep from 0 (t <= t0) to 1 (t >= t0 + duration)."""
    s = min(max((t - t0) / duration, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


def mirror_command(cmd: HandCommand) -> HandCommand:
    """The same command for the left patch: the mirror image across the patch's y-z plane.

    Positions flip ``x``; a rotation vector is a pseudovector, so it becomes ``-M r``
    (rotations about ``x`` keep their sign, about ``y`` and ``z`` flip). The posture is
    unchanged because the left patch is operated by the mirrored (left) hand.
    """
    return HandCommand(cmd.pos * _MIRROR, -cmd.rotvec * _MIRROR, cmd.posture, cmd.force)


def _base(p: MotionParams, dx: float = 0.0, dy: float = 0.0, z: float = 0.0) -> np.ndarray:
    return np.array([p.offset[0] + dx, p.offset[1] + dy, z])


def _edge_base(p: MotionParams, dy: float, z: float) -> np.ndarray:
    """Placement of a hand that grips near the upper/lower edges: the edges are felt, so the
    habitual offset matters less across the patch (y) than along it (x)."""
    return np.array([p.offset[0], 0.3 * p.offset[1] + dy, z])


def _yaw(p: MotionParams, extra: float = 0.0) -> np.ndarray:
    return np.array([0.0, 0.0, p.yaw + extra])


def _approach(
    t: float, p: MotionParams, land: float, duration: float = 0.45, lowest_start: float = 0.0
) -> float:
    """Height while descending from the hover height (or ``lowest_start``, if higher) to
    ``land`` over ``duration``."""
    h0 = max(p.hover, lowest_start)
    return h0 + (land - h0) * smooth(t, 0.0, duration)


_FLAT = Posture(np.full(5, 0.02), np.zeros(5), 0.1)  # fingers lie flat, pressing lightly
_PALM_Y = -0.028  # torque: palm centre below the patch centre, so fingers lie on the cells
TORQUE_SHIFT_M = 0.012  # torque: shear of the pressing hand's target (m)
TORQUE_TILT_DEG = 7.0  # torque: tilt lowering the leading edge (deg)
TORQUE_TWIST_DEG = 14.0  # torque clock/anticlock: twist about the normal (deg)


TORQUE_LAND_S = 0.45  # torque: the flat hand lands (end of its approach) (s)
# The moment or twist ramps in from the landing (start, duration) (s): a person puts the
# hand on and twists. The 0.3 s rise is an assumption, of the order of the time a
# voluntary force takes to reach its plateau (a few hundred ms).
TORQUE_ACT_S = (TORQUE_LAND_S, 0.3)
TORQUE_PRESS_S = (0.35, 0.2)  # torque: the force loop's target rises as the palm meets
# the surface (start, duration) (s): from the last 0.1 s of the approach (the palm is then
# within a few mm of the cells) to 0.1 s after the landing; chosen with the approach, an
# assumption like the approach's 0.45 s


def _torque(direction: str) -> Program:
    def program(t: float, p: MotionParams) -> HandCommand:
        t = t * p.speed
        z = _approach(t, p, 0.004, TORQUE_LAND_S)
        press = smooth(t, *TORQUE_PRESS_S)
        act = smooth(t, *TORQUE_ACT_S) * p.amplitude
        rot = _yaw(p)
        shift = np.zeros(3)
        if direction in TWISTS:
            rot = rot + np.array([0.0, 0.0, TWISTS[direction] * np.deg2rad(TORQUE_TWIST_DEG) * act])
        else:
            d = DIRECTIONS[direction]
            shift[:2] = TORQUE_SHIFT_M * act * d
            tilt = np.deg2rad(TORQUE_TILT_DEG) * act
            rot = rot + tilt * np.array([-d[1], d[0], 0.0])  # z x d: lowers the leading edge
        force = p.force * press if press > 0 else None
        return HandCommand(_base(p, 0.0, _PALM_Y, z) + shift, rot, _FLAT, force)

    return program


# Fingertips on a line about 58 mm beyond the palm centre and 46 mm below it (an average
# hand): each finger has its own flexion, so the short little finger reaches too.
_GRIP_FLEX = np.array([0.6, 0.5, 0.55, 0.9, 0.85])
_GRIP_CURL = np.array([0.9, 1.05, 1.0, 0.5, 0.95])
_OPEN_FLEX = np.full(5, 0.2)
_OPEN_CURL = np.array([0.4, 0.4, 0.4, 0.4, 0.3])


def _grab_posture(close: float) -> Posture:
    """Open hand (0) to fingertips on the upper cells and thumb tip on the lower ones (1)."""
    flex = _OPEN_FLEX + close * (_GRIP_FLEX - _OPEN_FLEX)
    curl = _OPEN_CURL + close * (_GRIP_CURL - _OPEN_CURL)
    return Posture(flex, curl, 1.8 + 0.2 * close)


GRAB_SHIFT_M = 0.015  # grab: how far the gripping hand tries to move the patch (m)
GRAB_TILT_DEG = 10.0  # grab: tilt toward the named direction (deg)
GRAB_TWIST_DEG = 18.0  # grab clock/anticlock: twist about the normal (deg)
_GRAB_Y = -0.022  # palm centre: fingertips then land on the upper cells, the thumb tip on
# the lower ones (tests/sim/test_motions.py)
_GRAB_Z = 0.045  # palm height while gripping (just inside the proximity range)


GRAB_CLOSE_S = (0.0, 0.3)  # grab: the fingers pre-shape the grip (start, duration) (s)
GRAB_APPROACH_S = 0.5  # grab: the palm descends to its gripping height: the grip lands (s)
# The pull or twist ramps in from the landing (start, duration) (s); the 0.3 s rise is the
# same assumption as the torque's.
GRAB_ACT_S = (GRAB_APPROACH_S, 0.3)
GRAB_START_Z = 0.08  # grab: the palm descends from at least this height (m), so the
# pre-shaped fingertips come down onto the cells instead of hooking the plate's rim


def _grab(direction: str) -> Program:
    def program(t: float, p: MotionParams) -> HandCommand:
        t = t * p.speed
        z = _approach(t, p, _GRAB_Z, GRAB_APPROACH_S, lowest_start=GRAB_START_Z)
        close = smooth(t, *GRAB_CLOSE_S)
        act = smooth(t, *GRAB_ACT_S) * p.amplitude
        rot = _yaw(p)
        shift = np.zeros(3)
        if direction in TWISTS:
            rot = rot + np.array([0.0, 0.0, TWISTS[direction] * np.deg2rad(GRAB_TWIST_DEG) * act])
        else:
            d = DIRECTIONS[direction]
            shift[:2] = GRAB_SHIFT_M * act * d
            rot = rot + np.deg2rad(GRAB_TILT_DEG) * act * np.array([-d[1], d[0], 0.0])
        return HandCommand(_edge_base(p, _GRAB_Y, z) + shift, rot, _grab_posture(close), None)

    return program


_POINT = Posture(np.array([0.75, 1.3, 1.3, 1.3, 0.7]), np.array([0.15, 1.4, 1.4, 1.4, 0.9]), 0.5)
_INDEX_X = 0.034  # hand-frame x of the index finger of an average hand (thumb side = -x)
TOUCH_PERIOD_S = 1.15  # touch: one stroke, lift and return (s)
_TOUCH_DOWN_S = 0.35  # touch: the fingertip starts its first descent (s)
TOUCH_LAND_S = _TOUCH_DOWN_S + 0.15  # the fingertip lands and its first stroke begins (s)


def _touch(toward: float) -> Program:
    """Fingertip strokes from the patch centre toward the +x (outside) or -x (inside) edge."""

    def program(t: float, p: MotionParams) -> HandCommand:
        t = t * p.speed
        period = TOUCH_PERIOD_S
        _, u = divmod(max(t - _TOUCH_DOWN_S, 0.0), period)
        stroke = smooth(u, 0.15, 0.6)  # on the surface from 0.15 to 0.75 of each period
        down = smooth(u, 0.0, 0.15) * (1.0 - smooth(u, 0.8, 0.2))
        if t > _TOUCH_DOWN_S:
            z = 0.045 + 0.02 * (1.0 - down)
        else:  # from the hover height to just above the surface
            z = p.hover + 0.02 + (0.045 - p.hover) * smooth(t, 0.0, _TOUCH_DOWN_S)
        x = _INDEX_X + toward * (0.004 + 0.055 * stroke * p.amplitude)
        force = 2.0 * np.sqrt(p.force / 12.0) if down > 0.95 else None
        pos = _base(p, x, -0.075, z)
        return HandCommand(pos, _yaw(p) + np.array([-0.25, 0.0, 0.0]), _POINT, force)

    return program


def poke(t: float, p: MotionParams) -> HandCommand:
    """A click on a cell: the index fingertip pressed on ``p.offset`` (canonical patch
    frame), lightly (``p.force``, force controlled), from 0.15 s on; not one of the 17
    classes (the console's cell pokes)."""
    down = smooth(t, 0.0, 0.15)
    z = 0.045 + 0.02 * (1.0 - down)
    force = p.force if down > 0.95 else None
    pos = _base(p, _INDEX_X + POKE_TIP_DX, -0.075 + POKE_TIP_DY, z)
    return HandCommand(pos, _yaw(p) + np.array([-0.25, 0.0, 0.0]), _POINT, force)


# Hand placement (m) that puts the pointing fingertip on the offset: measured, the most
# pressed cell is the poked one for 15 of 15 cells on each patch (every third cell), the
# load centroid within 2.4 mm (sd) of the cell centre (tests/control/test_poke.py).
POKE_TIP_DX = 0.0
POKE_TIP_DY = -0.014


PUSH_LAND_S = 0.45  # push: the heel lands and the force ramp begins (s)
_HEEL = Posture(np.full(5, -0.45), np.full(5, 0.05), 0.25)


def _push(t: float, p: MotionParams) -> HandCommand:
    """Heel of the palm pressed into the patch with a rising force, fingers lifted."""
    t = t * p.speed
    z = _approach(t, p, 0.003, PUSH_LAND_S)
    grow = 0.25 + 0.75 * smooth(t, PUSH_LAND_S, 1.6)  # the ramp starts as the heel lands
    # force control from 50 ms before the landing (the heel is then within ~1 mm)
    force = 1.6 * p.force * grow if t > PUSH_LAND_S - 0.05 else None
    tilt = np.array([np.deg2rad(9.0), 0.0, 0.0])  # heel (-y end) lower than the knuckles
    return HandCommand(_base(p, 0.0, 0.01, z), _yaw(p) + tilt, _HEEL, force)


PULL_PERIOD_S = 1.3  # pull: hook, drag, release (s)
_PULL_START_S = 0.3  # pull: the fingertips start hooking (s)
_PULL_DRAG_U = 0.2  # pull: the drag starts this far into each cycle, as the hook lands (s)
PULL_LAND_S = _PULL_START_S + _PULL_DRAG_U
_HOOK = Posture(
    np.concatenate([_GRIP_FLEX[:4], [-0.3]]), np.concatenate([_GRIP_CURL[:4], [0.0]]), 0.2
)


def _pull(t: float, p: MotionParams) -> HandCommand:
    """Fingertips hooked on the upper cells drag the patch down and out, repeatedly.

    Position controlled: the finger servos set the hooking load, which falls as the hand
    backs away from the patch while dragging.
    """
    t = t * p.speed
    _, u = divmod(max(t - _PULL_START_S, 0.0), PULL_PERIOD_S)
    hook = smooth(u, 0.0, 0.25) * (1.0 - smooth(u, 1.0, 0.25))
    drag = smooth(u, _PULL_DRAG_U, 0.7) * p.amplitude  # drags as soon as the hook holds
    depth = 0.004 * np.sqrt(p.force / 12.0)  # pressing harder = holding the hand lower
    if t > _PULL_START_S:
        z = _GRAB_Z - depth + 0.02 * (1.0 - hook) + 0.008 * drag
    else:  # from the hover height to the hooking height
        z = p.hover + 0.02 + (_GRAB_Z - p.hover) * smooth(t, 0.0, _PULL_START_S)
    pos = _edge_base(p, -0.019 - 0.03 * drag, z)
    return HandCommand(pos, _yaw(p), _HOOK, None)


def _no_touch(t: float, p: MotionParams) -> HandCommand:
    """Empty patch, a hovering hand, or a hand that approaches and retreats without contact."""
    t = t * p.speed
    variant = int(p.phase * 3)
    if variant == 0:  # nobody there: hand parked out of proximity range
        return HandCommand(_base(p, 0.0, 0.0, 0.3), _yaw(p), _FLAT, None)
    if variant == 1:  # hovering, drifting slowly
        drift = 0.01 * np.array([np.sin(1.3 * t + 6 * p.phase), np.sin(0.9 * t), 0.0])
        pos = _base(p, 0.0, _PALM_Y, p.hover + 0.008 * np.sin(2.1 * t)) + drift
        return HandCommand(pos, _yaw(p), _FLAT, None)
    low = 0.012 + 0.01 * p.phase  # closest approach stays clear of the surface
    z = low + (p.hover + 0.03 - low) * 0.5 * (1 + np.cos(2 * np.pi * t / 1.6))
    return HandCommand(_base(p, 0.0, _PALM_Y, z), _yaw(p), _FLAT, None)


def _registry() -> dict[str, Motion]:
    # "middle" windows: where a trick-2 prior starts (its full swing). Torque, grab and push
    # act from their landing (0.45-0.5 s) with a 0.3 s rise, so they are in full swing from
    # about 0.8 s; the windows start at 1.0 s (they started at 1.4 and 1.2 s when the
    # action began at 0.75-0.8 s), the rest are unchanged.
    out: dict[str, Motion] = {}
    for d in (*DIRECTIONS, *TWISTS):
        out[f"torque-{d}"] = Motion(f"torque-{d}", _torque(d), (1.0, 2.6), TORQUE_LAND_S, "flat")
        out[f"grab-{d}"] = Motion(f"grab-{d}", _grab(d), (1.0, 2.6), GRAB_APPROACH_S, "grip")
    for slug, toward in (("touch-outside", 1.0), ("touch-inside", -1.0)):
        out[slug] = Motion(slug, _touch(toward), (0.7, 2.5), TOUCH_LAND_S, "point")
    out["push"] = Motion("push", _push, (1.0, 2.6), PUSH_LAND_S, "heel")
    out["pull"] = Motion("pull", _pull, (0.8, 2.4), PULL_LAND_S, "hook")
    out["no-touch"] = Motion("no-touch", _no_touch, (0.5, 2.5), 0.0, "none", contact=False)
    return {slug: out[slug] for slug in CLASS_SLUGS}


MOTIONS: dict[str, Motion] = _registry()


def get_motion(slug: str) -> Motion:
    """The motion of class ``slug``; raises :class:`UnknownNameError` listing the 17."""
    if slug not in MOTIONS:
        raise UnknownNameError("contact-motion class", slug, CLASS_SLUGS)
    return MOTIONS[slug]
