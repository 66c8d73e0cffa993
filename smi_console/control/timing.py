"""Per-stage timing statistics of the live loop (CPU seconds per call, wall clock)."""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

STAGES: tuple[str, ...] = ("physics", "sensing", "inference", "mapping", "ik", "publish")


class StageTimer:
    """Keeps the last ``window`` durations of each stage and the total per stage.

    Args:
        window: samples kept per stage for percentiles.
    """

    def __init__(self, window: int = 2000) -> None:
        self.window = window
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
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.add(name, time.perf_counter() - t0)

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
