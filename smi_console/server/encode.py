"""JSON encoding of the loop's snapshots for the websocket stream and ``/api/status``.

A tick has one shape from the loop to the browser: the loop's
:class:`~smi_console.control.snapshot.Snapshot` is encoded here and nowhere else (the
safety block, the source block and the per-class probabilities in the console's class
order included). The keys are the API's (``server/schemas/live.py``).
"""

from __future__ import annotations

import base64
import math
from dataclasses import asdict
from typing import Any

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.control.mapping import COMMAND_NAMES
from smi_console.control.snapshot import Snapshot
from smi_console.skin.frame import SIDES
from smi_console.sources.base import SourceStatus

__all__ = ["COMMAND_NAMES", "frames_b64", "snapshot_json"]


def _round(a: np.ndarray, nd: int = 4) -> list:
    return np.round(np.asarray(a, dtype=np.float64), nd).tolist()


def _finite(x: float | None, nd: int = 3) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), nd)


def frames_b64(frames: np.ndarray) -> str:
    """``(2, 301)`` frame in [0, 1] → base64 of uint8 (0..255), row-major."""
    q = np.clip(np.asarray(frames, np.float32) * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return base64.b64encode(q.tobytes()).decode("ascii")


def _probs(snap: Snapshot) -> np.ndarray | None:
    """The probabilities in the console's class order (a model may order them otherwise)."""
    if snap.probs is None:
        return None
    p = np.asarray(snap.probs, np.float32)
    if tuple(snap.classes) == CLASS_SLUGS:
        return p
    full = np.zeros((len(SIDES), len(CLASS_SLUGS)), np.float32)
    for k, c in enumerate(snap.classes):
        if c in CLASS_SLUGS:
            full[:, CLASS_SLUGS.index(c)] = p[:, k]
    return full


def safety_json(snap: Snapshot, *, simulation: bool, loop_error: str | None) -> dict[str, Any]:
    """The safety block: the safety layer's state, teleop, IK, and the errors."""
    st = snap.safety
    ev = st.last_event
    out: dict[str, Any] = {
        "estop": bool(st.estop),
        "watchdog": "overdue" if st.watchdog else "ok",
        "malformed": bool(st.malformed),
        "side_stopped": list(st.side_stopped),
        "side_stale": list(st.side_stale),
        "teleop": bool(snap.teleop),
        "base_locked": bool(snap.base_locked),
        "ik": "ok" if snap.ik_ok else snap.ik_message,
        "simulation": simulation,
        "last_event": None if ev is None else ev.detail,
    }
    if snap.last_error:
        out["last_error"] = snap.last_error
    if loop_error:
        out["loop_error"] = loop_error
    return out


def source_json(status: SourceStatus | None) -> dict[str, Any] | None:
    """The source block: what it is, whether it can inject, its position or stream."""
    if status is None:
        return None
    out: dict[str, Any] = {
        "kind": status.kind,
        "name": status.name,
        "can_inject": status.can_inject,
        "note": status.note,
        "position": None if status.position is None else list(status.position),
        "looping": status.looping,
        "ended": status.ended,
    }
    s = status.stream
    if s is not None:
        out["stream"] = asdict(s) | {
            "rate_hz": [round(r, 1) for r in s.rate_hz],
            "latency_ms": _finite(s.latency_ms, 2),
            "latency_p95_ms": _finite(s.latency_p95_ms, 2),
            "silent_s": _finite(s.silent_s, 3),
        }
    return out


def injecting_json(status: SourceStatus | None) -> dict[str, Any] | None:
    """Per side, what the simulated hand does (``None`` when idle)."""
    if status is None or not status.injecting:
        return None
    return {
        side: {"motion": p.motion, "since": round(p.since, 3), "until": _finite(p.until)}
        | ({} if p.poke is None else {"poke": p.poke})
        for side, p in status.injecting.items()
    }


def snapshot_json(
    snap: Snapshot,
    *,
    simulation: bool = True,
    loop_error: str | None = None,
    with_frames: bool = True,
) -> dict[str, Any]:
    """The JSON-ready form of a tick (probabilities, prediction, commands, safety, ...)."""
    probs = _probs(snap)
    pred = [None, None] if probs is None else [CLASS_SLUGS[int(i)] for i in probs.argmax(axis=1)]
    latency = {k: round(float(v), 3) for k, v in snap.timings_ms.items()}
    for side, v in snap.latency_ms.items():
        if v is not None:
            latency[f"contact→command {side}"] = round(float(v), 3)
    out: dict[str, Any] = {
        "seq": int(snap.seq),
        "t": round(float(snap.t), 3),
        "probs": None if probs is None else _round(probs),
        "pred": pred,
        "commands": _round(snap.commands),
        "ft": _round(snap.ft, 3),
        "safety": safety_json(snap, simulation=simulation, loop_error=loop_error),
        "latency_ms": latency,
        "rtf": round(float(snap.rtf), 3),
        "injecting": injecting_json(snap.source),
        "source": source_json(snap.source),
        "frame_valid": list(snap.frame_valid),
        "model": snap.model,
        "targets": {f"{side}_target": _round(p[0], 4) for side, p in snap.targets.items()},
        "task": None if snap.task is None else asdict(snap.task),
    }
    if with_frames:
        out["frames"] = frames_b64(snap.frames)
    return out
