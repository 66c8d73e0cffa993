"""Stored trajectories played through the live loop: what the console would have made of
them, tick by tick (``smi-console session export --model``).

The trajectories go one after another on one 100 Hz timeline, as the exporters lay them
(:func:`~smi_console.data.bag_layout.place`): a trajectory plays on its own patch while
the other holds its last values, marked as not delivering (its side stops, as on the real
skin). The loop is the console's own (:class:`~.loop.TeleopLoop` on a
:class:`~smi_console.sources.replay.ReplaySource`: classifier, mapping, safety, IK and the
simulated robot), ticked as fast as it goes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from smi_console.data.bag_foxglove import LoopTick
from smi_console.data.bag_layout import TICK_NS
from smi_console.data.records import Trajectory
from smi_console.skin.frame import FRAME_SHAPE, SIDES
from smi_console.sources.replay import ReplaySource
from smi_console.sources.sim import build_robot_scene

from .loop import TeleopLoop


def timeline(trajectories: Sequence[Trajectory]) -> tuple[np.ndarray, np.ndarray]:
    """``(T, 2, 301)`` frames and ``(T, 2)`` validity: each trajectory on its patch in turn."""
    n = sum(len(t.signals) for t in trajectories)
    frames = np.zeros((n, *FRAME_SHAPE), np.float32)
    valid = np.zeros((n, 2), bool)
    last = np.zeros(FRAME_SHAPE, np.float32)
    at = 0
    for t in trajectories:
        k = SIDES.index(t.record.side)  # type: ignore[arg-type]
        x = np.asarray(t.signals, np.float32)
        frames[at : at + len(x)] = last
        frames[at : at + len(x), k] = x
        valid[at : at + len(x), k] = True
        last[k] = x[-1]
        at += len(x)
    return frames, valid


def replay_ticks(
    trajectories: Sequence[Trajectory], model_dir: str | Path, *, start_ns: int
) -> tuple[list[LoopTick], tuple[str, ...]]:
    """The loop's probabilities and commands per tick, stamped on the exporters' timeline,
    and the model's class order."""
    from smi_console.classifier.stream import StreamingClassifier

    frames, valid = timeline(trajectories)
    clf = StreamingClassifier.load(model_dir)
    loop = TeleopLoop(
        build_robot_scene(),
        ReplaySource(frames, valid=valid, name="session"),
        clf,
        model_name=Path(model_dir).name,
    )
    out = []
    for k in range(len(frames)):
        snap = loop.tick()
        probs = snap.probs if snap.probs is not None else np.zeros((2, len(snap.classes)))
        out.append(LoopTick(start_ns + k * TICK_NS, np.array(probs), np.array(snap.commands)))
    return out, tuple(snap.classes)
