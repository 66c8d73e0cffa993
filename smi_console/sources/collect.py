"""A source's frames gathered for a while: what ``smi-console skin health`` assesses.

A recording (replay, bag) is read as fast as it goes, once; a network source is read in
real time, one frame per 10 ms as the live loop would; the simulation steps its own
physics with the hands parked (the patches at rest).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from smi_console.skin.frame import FRAME_SHAPE, RATE_HZ

from .base import StreamStats
from .spec import SourceSpec, open_source


@dataclass(frozen=True)
class Collected:
    """Frames of a source, with what it said about each.

    Attributes:
        frames: ``(T, 2, 301)``.
        valid: ``(T, 2)`` which patch delivered.
        stamps: ``(T,)`` sensor timestamps (s), NaN where unknown.
        seq: ``(T,)`` sequence numbers, NaN where unknown.
        arrival: ``(T,)`` when each was read (s, the same clock as a network source's
            stamps), NaN for recordings.
        ticks: ticks read, frames or not (a network source's silent ticks count).
        stream: a network source's counters at the end.
    """

    frames: np.ndarray
    valid: np.ndarray
    stamps: np.ndarray
    seq: np.ndarray
    arrival: np.ndarray
    ticks: int
    stream: StreamStats | None


def collect(spec: SourceSpec, seconds: float, *, seed: int = 0) -> Collected:
    """Up to ``seconds`` of frames from the source ``spec`` names."""
    n = max(1, int(round(seconds * RATE_HZ)))
    scene = None
    if spec.kind == "sim":
        from .sim import build_teleop_scene

        scene = build_teleop_scene(seed=seed)
        scene.reset()
    source = open_source(spec, scene=scene, seed=seed, loop=False)
    rows: list[tuple] = []
    ticks = 0
    try:
        t0 = time.perf_counter()
        for k in range(n):
            t = k / RATE_HZ
            if scene is not None:
                source.begin(scene.time)
                scene.step(scene.config.steps_per_frame)
                t = scene.time
            elif spec.kind == "udp":  # real time: one read per 10 ms
                time.sleep(max(0.0, t0 + (k + 1) / RATE_HZ - time.perf_counter()))
            got = source.read(t)
            ticks += 1
            if got is None:
                if source.status().ended:
                    break  # the recording ended (an empty tick of a bag goes on)
                continue
            arrival = time.time() if spec.kind == "udp" else np.nan
            stamp = np.nan if got.stamp is None else got.stamp
            seq = np.nan if got.seq is None else got.seq
            rows.append((got.values, got.valid, stamp, seq, arrival))
        stream = source.status().stream
    finally:
        source.close()
    if not rows:
        empty = np.zeros(0)
        return Collected(np.zeros((0, *FRAME_SHAPE), np.float32), np.zeros((0, 2), bool), empty,
                         empty, empty, ticks, stream)  # fmt: skip
    frames, valid, stamps, seq, arrival = zip(*rows, strict=True)
    return Collected(
        np.stack(frames).astype(np.float32),
        np.array(valid, bool),
        np.array(stamps, float),
        np.array(seq, float),
        np.array(arrival, float),
        ticks,
        stream,
    )
