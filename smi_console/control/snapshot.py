"""The immutable view of one live-loop tick, published for the console and the CLI.

A new :class:`Snapshot` replaces the previous one at every 100 Hz tick (one attribute
assignment, atomic for readers on other threads). Arrays in it are read-only copies.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import mujoco
import numpy as np

from smi_console.skin.frame import FRAME_SHAPE
from smi_console.sources.base import SourceStatus

from .safety import SafetyState

Pose = tuple[np.ndarray, np.ndarray]  # position (3,), quaternion wxyz (4,)


def frozen(a: np.ndarray | None) -> np.ndarray | None:
    """A read-only copy of ``a``."""
    if a is None:
        return None
    out = np.array(a, copy=True)
    out.setflags(write=False)
    return out


def compose(base: Pose, local_wxyz_xyz: np.ndarray) -> Pose:
    """World pose (read-only) of a pose given in the base frame as ``wxyz xyz``."""
    pos, quat = base
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, quat)
    q = np.empty(4)
    mujoco.mju_mulQuat(q, quat, local_wxyz_xyz[:4])
    return frozen(pos + rot.reshape(3, 3) @ local_wxyz_xyz[4:]), frozen(q)


TaskState = Literal["loaded", "starting", "running", "taken-over", "success", "failed"]


@dataclass(frozen=True)
class TaskStatus:
    """Where a demonstration task stands in the live loop (the console's task panel).

    Attributes:
        task: the task's name ("coffee").
        title: what it is ("make coffee").
        state: ``loaded`` (its scene is up, no demo running), ``starting`` (reset, the
            objects placed, settling), ``running`` (the simulated operator works),
            ``taken-over`` (a person injected: the operator waits), ``success``,
            ``failed``.
        step: the current step's name.
        step_index: its index (0-based; equal to ``steps`` once all are done).
        steps: how many steps the task has.
        elapsed_s: simulated time since the demo started (s).
        motions: contact motions the operator has performed.
        misread: of those, the ones the robot obeyed as another class.
        redos: times the operator went back to take hold again (a step's precondition
            failed for the operator's ``lost_after_s``).
        seed: the seed of the object placement.
        message: why it failed, or what to do next.
    """

    task: str
    title: str
    state: TaskState = "loaded"
    step: str = ""
    step_index: int = 0
    steps: int = 0
    elapsed_s: float = 0.0
    motions: int = 0
    misread: int = 0
    redos: int = 0
    seed: int = 0
    message: str = ""


@dataclass(frozen=True)
class Snapshot:
    """One tick of the live loop.

    Attributes:
        seq: tick number since the loop was built (100 Hz ticks).
        t: simulated time (s).
        frames: ``(2, 301)`` skin frame of the tick (zeros if none or malformed).
        frame_ok: whether a well-formed frame arrived this tick.
        frame_valid: per patch (left, right), whether it delivered this tick.
        frame_stamp: the sensor's timestamp of the frame (s, the source's clock), if known.
        frame_seq: the sensor's sequence number of the frame, if known.
        probs: ``(2, n_classes)`` classifier output of the tick, ``None`` without one.
        probs_avg: ``(2, n_classes)`` the mapping's window average.
        classes: class order of ``probs``.
        ft: ``(2, 3)`` pseudo-force per patch (N, patch frame).
        commands_raw: ``(2, 8)`` mapped commands before safety (command frames).
        commands: ``(2, 8)`` commands applied (after safety, the teleop switch and the
            base lock).
        teleop: whether teleoperation is enabled.
        safety: the safety layer's state.
        ik_ok: whether the last IK step was solved and applied.
        ik_message: why not, if it was not.
        ik_failures: IK steps not applied since the start.
        arm_q: ``(2, 6)`` joint position targets (left, right).
        gripper: ``(2,)`` gripper position targets (m).
        wheel: ``(2,)`` wheel speed commands (rad/s).
        ee: side -> world pose of the end effector now.
        targets: side -> world pose of the IK target.
        base: world pose of the base.
        xpos: ``(nbody, 3)`` world positions of every body (for the 3D view).
        xquat: ``(nbody, 4)`` world orientations (wxyz) of every body.
        timings_ms: per stage, the last duration (ms).
        rtf: real-time factor over the last second (simulated / wall time).
        latency_ms: per side, the last contact-to-first-command latency (ms), if any.
        source: what the frame source is and does.
        model: name of the active classifier, ``None`` when off.
        last_error: the last intent that failed, as text.
        task: the demonstration task of a task scene, ``None`` in the plain scene.
        base_locked: whether the mobile base is locked (wheel commands not applied).
    """

    seq: int
    t: float
    frames: np.ndarray
    frame_ok: bool
    frame_valid: tuple[bool, bool]
    frame_stamp: float | None
    frame_seq: int | None
    probs: np.ndarray | None
    probs_avg: np.ndarray
    classes: tuple[str, ...]
    ft: np.ndarray
    commands_raw: np.ndarray
    commands: np.ndarray
    teleop: bool
    safety: SafetyState
    ik_ok: bool
    ik_message: str
    ik_failures: int
    arm_q: np.ndarray
    gripper: np.ndarray
    wheel: np.ndarray
    ee: dict[str, Pose]
    targets: dict[str, Pose]
    base: Pose
    xpos: np.ndarray | None = None
    xquat: np.ndarray | None = None
    timings_ms: dict[str, float] = field(default_factory=dict)
    rtf: float = 0.0
    latency_ms: dict[str, float | None] = field(default_factory=dict)
    source: SourceStatus | None = None
    model: str | None = None
    last_error: str = ""
    task: TaskStatus | None = None
    base_locked: bool = False


_ZERO_POSE: Pose = (frozen(np.zeros(3)), frozen(np.array([1.0, 0.0, 0.0, 0.0])))


def blank_snapshot(
    seq: int,
    t: float,
    *,
    safety: SafetyState,
    teleop: bool = False,
    base_locked: bool = False,
    classes: tuple[str, ...] = (),
    source: SourceStatus | None = None,
    model: str | None = None,
    rtf: float = 1.0,
) -> Snapshot:
    """A tick with no frame and no motion (zero commands, the robot at the origin): what a
    loop without physics publishes (the console's idle stand-in)."""
    two = frozen(np.zeros(2))
    return Snapshot(
        seq=seq,
        t=t,
        frames=frozen(np.zeros(FRAME_SHAPE, np.float32)),
        frame_ok=False,
        frame_valid=(False, False),
        frame_stamp=None,
        frame_seq=None,
        probs=None,
        probs_avg=frozen(np.zeros((2, len(classes)))),
        classes=classes,
        ft=frozen(np.zeros((2, 3))),
        commands_raw=frozen(np.zeros((2, 8))),
        commands=frozen(np.zeros((2, 8))),
        teleop=teleop,
        safety=safety,
        ik_ok=True,
        ik_message="",
        ik_failures=0,
        arm_q=frozen(np.zeros((2, 6))),
        gripper=two,
        wheel=two,
        ee={},
        targets={},
        base=_ZERO_POSE,
        rtf=rtf,
        source=source,
        model=model,
        base_locked=base_locked,
    )
