"""JSON encoding of live views for the websocket stream and ``/api/status``."""

from __future__ import annotations

import base64
from typing import Any

import numpy as np

from smi_console.classes import CLASS_SLUGS
from smi_console.server.live import View

COMMAND_NAMES: tuple[str, ...] = ("vx", "vy", "vz", "wx", "wy", "wz", "gripper", "wheel")


def _round(a: np.ndarray, nd: int = 4) -> list:
    return np.round(np.asarray(a, dtype=np.float64), nd).tolist()


def frames_b64(frames: np.ndarray) -> str:
    """``(2, 301)`` frame in [0, 1] → base64 of uint8 (0..255), row-major."""
    q = np.clip(np.asarray(frames, np.float32) * 255.0 + 0.5, 0, 255).astype(np.uint8)
    return base64.b64encode(q.tobytes()).decode("ascii")


def view_json(view: View, *, with_frames: bool = True) -> dict[str, Any]:
    """The JSON-ready form of a view (probabilities, prediction, commands, safety, ...)."""
    probs = None if view.probs is None else np.asarray(view.probs)
    pred = [None, None] if probs is None else [CLASS_SLUGS[int(i)] for i in probs.argmax(axis=1)]
    out: dict[str, Any] = {
        "seq": int(view.seq),
        "t": round(float(view.t), 3),
        "probs": None if probs is None else _round(probs),
        "pred": pred,
        "commands": _round(view.commands),
        "ft": _round(view.ft, 3),
        "safety": dict(view.safety),
        "latency_ms": {k: round(float(v), 3) for k, v in view.latency_ms.items()},
        "rtf": round(float(view.rtf), 3),
        "injecting": view.injecting,
        "model": view.model,
        "targets": {k: _round(p[0], 4) for k, p in view.targets.items()},
    }
    if with_frames:
        out["frames"] = frames_b64(view.frames)
    return out
