"""``smi-console bench self-motion``: spurious commands from the robot's own motion.

The paper notes that the robot's own motion shows as noise to the sensors (its PLA
support oscillated when the operator let go). Here nobody touches the patches: the
operator hands stay parked, and the robot moves on a script (:class:`SelfMotionDrive`):
both end effectors sweep 4 cm forth and back along each axis of their command frame
(sinusoidal velocity, peak 6.3 cm/s) and turn 0.3 rad about the outward axis, the base
drives forward and back at 3 rad/s (0.24 m/s) and turns on the spot, each motion
starting at the safety layer's acceleration limit and stopping at once (as a release
does), then all of it together. The script drives the robot through the live loop's
``drive`` hook (:class:`~smi_console.control.loop.TeleopLoop`): the patches are read
through the physics (the accelerometers see the robot's motion), the classifier (the
shipped model unless ``--model``) runs, the mapping computes commands and the safety
layer gates them with teleop on, but the robot obeys only the script.

Counted per patch, on the 20 Hz command ticks:

* **mapped**: the mapping's commands (eqs. 9-10 after the deadzone and saturation,
  before the safety layer); a *spurious command* is an onset: a run of consecutive
  command ticks with any command non-zero counts once (per minute), beside the share of
  command ticks with any non-zero command and the classes whose probability drove them
  (the positive class of a positive command, the negative class of a negative one;
  counted in command ticks, several per tick when several commands are non-zero);
* **gated**: the same after the safety layer (what teleop would have applied);
* the classifier alone: the share of command ticks whose window-mean argmax is not
  No touch, and its top classes.

Each support runs twice, the robot moving and, as the baseline, standing still for the
same time (sensor noise only), each after ``SETTLE_S`` uncounted seconds of the robot
standing still (a fresh classifier state reads a few seconds of an empty patch as
something else). Also reported: how far the robot moved (end-effector
sweep in the base frame, base path and turn), the true pad forces (N, 0 = untouched),
the patches' ``|F_t|`` (N) and the accelerometers' deviation (m/s^2, per channel std
over time, mean over cells and axes).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from dataclasses import dataclass
from typing import Any

import numpy as np

from smi_console.control.mapping import COMMAND_NAMES, N_COMMANDS
from smi_console.control.safety import SafetyConfig
from smi_console.skin.frame import SIDES

SUPPORT_CHOICES = ("elastomer", "pla", "both")
SETTLE_S = 3.0  # the robot stands still first, uncounted: the classifier's start-up (s)
SEGMENT_S = 2.0  # one scripted motion (s)
ARM_SWEEP_M = 0.04  # end-effector sweep, forth and back in one segment (m)
ARM_TURN_RAD = 0.3  # end-effector turn about the outward axis, forth and back (rad)
WHEEL_RAD_S = 3.0  # forward/back wheel speed (rad/s; 0.24 m/s on 8 cm wheels)
TURN_RAD_S = 2.0  # wheel speed of a turn on the spot (rad/s, opposite per side)
_WHEEL = COMMAND_NAMES.index("wheel")
WHEEL_ACCEL = SafetyConfig().max_accel[_WHEEL]  # rad/s^2: the safety layer's wheel limit
# (the arm command that sweeps, or None; (left wheel, right wheel) in rad/s), in this order
_SEGMENTS: tuple[tuple[str | None, tuple[float, float]], ...] = (
    ("vx", (0.0, 0.0)),  # end effectors forward and back
    (None, (WHEEL_RAD_S, WHEEL_RAD_S)),  # base forward
    ("vy", (0.0, 0.0)),  # end effectors up and down
    (None, (-WHEEL_RAD_S, -WHEEL_RAD_S)),  # base back
    ("vz", (0.0, 0.0)),  # end effectors out and in
    (None, (-TURN_RAD_S, TURN_RAD_S)),  # base turns left
    ("wz", (0.0, 0.0)),  # end effectors turn about the outward axis
    (None, (TURN_RAD_S, -TURN_RAD_S)),  # base turns right
    ("vx", (WHEEL_RAD_S, WHEEL_RAD_S)),  # together
    ("vy", (-TURN_RAD_S, TURN_RAD_S)),
    ("vz", (-WHEEL_RAD_S, -WHEEL_RAD_S)),
    (None, (0.0, 0.0)),  # still: what the stop leaves ringing
)


@dataclass(frozen=True)
class SelfMotionDrive:
    """The robot's scripted motion: loop time (s) -> ``(2, 8)`` commands (rows left, right),
    in the mapping's units and command frames, both sides the same row (the left side's
    frame is the mirror image, so the arms move symmetrically). ``still``: all zero."""

    still: bool = False
    start_s: float = 0.0  # loop time at which the script starts

    def __call__(self, t: float) -> np.ndarray:
        out = np.zeros((2, N_COMMANDS))
        tau = t - self.start_s
        if self.still or tau < 0:
            return out
        k, u = divmod(tau, SEGMENT_S)
        arm, wheels = _SEGMENTS[int(k) % len(_SEGMENTS)]
        if arm is not None:  # sinusoidal velocity: 0 at both ends, back where it started
            w = 2 * np.pi / SEGMENT_S
            amp = (ARM_TURN_RAD if arm.startswith("w") else ARM_SWEEP_M) / 2
            out[:, COMMAND_NAMES.index(arm)] = amp * w * np.sin(w * u)
        ramp = min(1.0, u * WHEEL_ACCEL / max(WHEEL_RAD_S, TURN_RAD_S))
        out[:, _WHEEL] = np.asarray(wheels) * ramp
        return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--support", choices=SUPPORT_CHOICES, default="both", help="patch support")
    p.add_argument("--seconds", type=float, default=60.0, help="simulated seconds per run")
    p.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    p.add_argument("--model", default=None, help="classifier (default: the shipped model)")


def _onsets(nonzero: np.ndarray) -> int:
    """Runs of consecutive ``True`` in a 1-D boolean array."""
    nz = np.asarray(nonzero, bool)
    return int(nz[0]) + int(np.sum(nz[1:] & ~nz[:-1])) if nz.size else 0


def _driving_classes(cmds: np.ndarray, positive, negative) -> Counter:
    """Per class, command ticks in which it drove a non-zero command (``cmds`` ``(n, 8)``)."""
    out: Counter = Counter()
    for i in range(N_COMMANDS):
        out[positive[i]] += int(np.sum(cmds[:, i] > 0))
        out[negative[i]] += int(np.sum(cmds[:, i] < 0))
    return +out


def _top(counter: Counter, n: int = 3) -> str:
    return ", ".join(f"{c} {k}" for c, k in counter.most_common(n)) or "-"


def _count(cmds: np.ndarray, minutes: float, positive, negative) -> dict[str, Any]:
    """Spurious-command counts of one patch from its ``(n, 8)`` command ticks."""
    nz = np.any(cmds != 0, axis=1)
    onsets = _onsets(nz)
    return {
        "onsets": onsets,
        "per_minute": onsets / minutes,
        "share_of_ticks": float(nz.mean()) if nz.size else 0.0,
        "ticks_nonzero": int(nz.sum()),
        "top_classes": _top(_driving_classes(cmds, positive, negative)),
    }


def run_one(
    support: str, seconds: float, seed: int, model_dir, still: bool = False
) -> dict[str, Any]:
    """One run on ``support``: the robot moving (or ``still``) for ``seconds``, untouched."""
    from smi_console.classes import NO_TOUCH
    from smi_console.classifier.stream import StreamingClassifier
    from smi_console.control.loop import LoopConfig, TeleopLoop
    from smi_console.sources.sim import SimSource, build_teleop_scene

    scene = build_teleop_scene(support, seed=seed)
    source = SimSource(scene, seed=seed)
    clf = StreamingClassifier.load(model_dir)
    loop = TeleopLoop(scene, source, clf, LoopConfig(teleop=True))
    loop.drive = SelfMotionDrive(still=still, start_s=scene.time + SETTLE_S)
    loop.run(SETTLE_S)
    mapping = loop.config.mapping
    every = mapping.steps_per_command
    classes = loop.classes
    n = int(round(seconds / 0.01))
    raw, gated, argmax, force = [], [], [], []
    ee, base_xy, yaw, pads, accel = [], [], [], [], []
    wall0 = time.perf_counter()
    for _ in range(n):
        s = loop.tick()
        pads.append(source.contact_force())
        accel.append(np.asarray(s.frames)[:, np.r_[4:301:7, 5:301:7, 6:301:7]])
        if s.seq % every:
            continue
        raw.append(np.asarray(s.commands_raw))
        gated.append(np.asarray(s.commands))
        probs, f = loop.mapper.averaged()
        argmax.append(np.argmax(probs, axis=1))
        force.append(f)
        pos, quat = s.base
        rot = _rot(quat)
        ee.append([rot.T @ (s.ee[side][0] - pos) for side in SIDES])
        base_xy.append(pos[:2])
        yaw.append(np.arctan2(rot[1, 0], rot[0, 0]))
    wall = time.perf_counter() - wall0
    raw_a, gated_a, arg_a = np.array(raw), np.array(gated), np.array(argmax)
    force_a, pads_a, accel_a = np.array(force), np.array(pads), np.array(accel)
    ee_a, xy = np.array(ee), np.array(base_xy)
    minutes = seconds / 60.0
    nt = classes.index(NO_TOUCH)
    per_patch = {}
    for k, side in enumerate(SIDES):
        touched = arg_a[:, k] != nt
        per_patch[side] = {
            "mapped": _count(raw_a[:, k], minutes, mapping.positive, mapping.negative),
            "gated": _count(gated_a[:, k], minutes, mapping.positive, mapping.negative),
            "classifier_not_no_touch_share": float(touched.mean()),
            "classifier_top": _top(Counter(classes[i] for i in arg_a[touched, k])),
            "F_t_median_n": float(np.median(force_a[:, k])),
            "F_t_max_n": float(force_a[:, k].max()),
            "pad_force_max_n": float(pads_a[:, k].max()),
            # per channel std over time, in m/s^2 (frame 0..1 = -2 g..+2 g)
            "accel_std_ms2": float(np.mean(np.std(accel_a[:, k], axis=0)) * 4 * 9.80665),
        }
    path = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))) if len(xy) > 1 else 0.0
    turn = np.unwrap(np.array(yaw))
    return {
        "support": support,
        "robot": "still" if still else "moving",
        "seconds": seconds,
        "command_ticks": len(raw_a),
        "ee_sweep_cm": {
            side: float(100 * np.max(np.ptp(ee_a[:, k], axis=0))) for k, side in enumerate(SIDES)
        },
        "base_path_cm": 100 * path,
        "base_turn_range_rad": float(np.ptp(turn)) if turn.size else 0.0,
        "ik_failures": loop.ik.failures,
        "patches": per_patch,
        "wall_s": wall,
    }


def _rot(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a wxyz quaternion."""
    w, x, y, z = quat
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _row(r: dict[str, Any]) -> str:
    cells = []
    for side in SIDES:
        m, g = r["patches"][side]["mapped"], r["patches"][side]["gated"]
        cells.append(
            f"{side} {m['per_minute']:.1f}/min ({100 * m['share_of_ticks']:.1f} % ticks; "
            f"gated {g['per_minute']:.1f}/min) top: {m['top_classes']}"
        )
    return f"{r['seconds']:g} s | " + " | ".join(cells)


def run(args: argparse.Namespace) -> dict[str, Any]:
    from smi_console.server.bootstrap import shipped_model_dir

    seconds = 5.0 if args.quick else float(args.seconds)
    model = args.model or shipped_model_dir()
    if model is None:
        from smi_console.errors import ConfigError

        raise ConfigError("no model ships with this installation: pass --model DIR")
    supports = ("elastomer", "pla") if args.support == "both" else (args.support,)
    runs = [
        run_one(sup, seconds, args.seed, model, still)
        for sup in supports
        for still in (False, True)
    ]
    out: dict[str, Any] = {"model": str(model), "seed": args.seed}
    if not args.json:
        out["table (spurious mapped commands per minute, share of command ticks)"] = {
            f"{r['support']} {r['robot']}": _row(r) for r in runs
        }
    for r in runs:
        out[f"{r['support']}_{r['robot']}"] = r
    return out
