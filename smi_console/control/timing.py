"""Per-stage timing statistics of the live loop (wall clock or this thread's CPU time)."""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Literal

import numpy as np

Clock = Literal["wall", "cpu"]
_CLOCKS = {"wall": time.perf_counter, "cpu": time.thread_time}

STAGES: tuple[str, ...] = ("physics", "sensing", "inference", "mapping", "ik", "publish")


class StageTimer:
    """Keeps the last ``window`` durations of each stage and the total per stage.

    Args:
        window: samples kept per stage for percentiles.
        clock: ``wall`` (perf_counter: latency) or ``cpu`` (this thread's CPU time: cost).
    """

    def __init__(self, window: int = 2000, clock: Clock = "wall") -> None:
        self.window = window
        self.clock = clock
        self._now = _CLOCKS[clock]
        self.reset()

    def reset(self) -> None:
        """Forget everything."""
        self.samples: dict[str, deque[float]] = {s: deque(maxlen=self.window) for s in STAGES}
        self.total: dict[str, float] = dict.fromkeys(STAGES, 0.0)
        self.calls: dict[str, int] = dict.fromkeys(STAGES, 0)
        self.last: dict[str, float] = dict.fromkeys(STAGES, 0.0)

    @contextmanager
    def stage(self, name: str) -> Iterator[None]:
        """Time the enclosed block as stage ``name``."""
        now = self._now
        t0 = now()
        try:
            yield
        finally:
            self.add(name, now() - t0)

    def add(self, name: str, seconds: float) -> None:
        """Record one duration."""
        if name not in self.samples:
            self.samples[name] = deque(maxlen=self.window)
            self.total[name], self.calls[name] = 0.0, 0
        self.samples[name].append(seconds)
        self.total[name] += seconds
        self.calls[name] += 1
        self.last[name] = seconds

    def summary(self) -> dict[str, dict[str, float]]:
        """Per stage: calls, total s, mean/p50/p99 ms over the window."""
        out: dict[str, dict[str, float]] = {}
        for name, buf in self.samples.items():
            if not buf:
                continue
            a = np.asarray(buf) * 1e3
            out[name] = {
                "calls": float(self.calls[name]),
                "total_s": self.total[name],
                "mean_ms": float(a.mean()),
                "p50_ms": float(np.percentile(a, 50)),
                "p99_ms": float(np.percentile(a, 99)),
            }
        return out
