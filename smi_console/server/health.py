"""Skin health of the live source, for the console's panel (``GET /api/health``).

:func:`~smi_console.skin.health.assess` runs over the last frames the loop received
(with which patch delivered each), at most once a second however many pages ask; the
answer is the compact form the panel draws on the patch layout (a verdict and a reason
per cell), with the stream's own counters where the source is a network stream.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from smi_console.server.encode import source_json
from smi_console.server.live import LiveLoop
from smi_console.skin.frame import RATE_HZ, SIDES

WINDOW_S = 15.0  # frames assessed (drift needs >= 10 s of rest; see skin.health)
MIN_FRAMES = 50  # fewer than this: nothing to judge yet
CACHE_S = 1.0


class LiveHealth:
    """The panel's health report, recomputed at most every :data:`CACHE_S` seconds."""

    def __init__(self, loop: LiveLoop) -> None:
        self.loop = loop
        self._lock = threading.Lock()
        self._cached: tuple[float, dict[str, Any]] | None = None

    def report(self) -> dict[str, Any]:
        """The compact report (see :func:`compact`)."""
        with self._lock:
            now = time.monotonic()
            if self._cached is not None and now - self._cached[0] < CACHE_S:
                return self._cached[1]
            out = self._compute()
            self._cached = (now, out)
            return out

    def _compute(self) -> dict[str, Any]:
        from smi_console.skin.health import assess

        frames, valid = self.loop.history_with_validity(int(WINDOW_S * RATE_HZ))
        snap = self.loop.snapshot()
        stream = source_json(snap.source)
        base = {"window_s": round(len(frames) / RATE_HZ, 2), "stream": (stream or {}).get("stream")}
        if len(frames) < MIN_FRAMES or not valid.any():
            return base | {
                "verdict": "unknown",
                "problems": ["no skin frames yet: nothing to judge"],
                "patches": None,
            }
        return base | compact(assess(frames, valid=valid).to_json())


def compact(report: dict[str, Any], max_problems: int = 12) -> dict[str, Any]:
    """The panel's form of ``HealthReport.to_json()``: per patch its verdict, counts and
    notes, and per cell ``[verdict, reason]``; the first problems."""
    return {
        "verdict": report["verdict"],
        "problems": report["problems"][:max_problems],
        "patches": {
            side: {
                "verdict": p["verdict"],
                "counts": p["counts"],
                "notes": p["notes"],
                "rest_s": p["rest_s"],
                "cells": [[c["verdict"], c["reason"]] for c in p["cells"]],
            }
            for side, p in ((s, report["patches"][s]) for s in SIDES)
        },
    }
