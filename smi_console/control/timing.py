"""Per-stage timing statistics of the live loop (wall clock or this thread's CPU time)."""

from __future__ import annotations

import os
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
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


def raise_thread_priority(niceness: int) -> int | None:
    """Ask the OS to run the calling thread at ``niceness`` (Linux: per thread).

    A live loop beside a browser rendering in software, or beside training, gets its
    time slices first. Lowering niceness below 0 needs ``CAP_SYS_NICE`` (or root);
    without it the thread keeps its niceness. Returns the niceness the thread runs at,
    ``None`` where the OS has no per-thread niceness (then nothing is changed).
    """
    if not sys.platform.startswith("linux") or not hasattr(os, "setpriority"):
        return None
    tid = threading.get_native_id()
    try:
        os.setpriority(os.PRIO_PROCESS, tid, int(niceness))
    except OSError:  # PermissionError included: keep the current niceness
        pass
    try:
        return os.getpriority(os.PRIO_PROCESS, tid)
    except OSError:
        return None


class Pacer:
    """Keeps a loop's ticks locked to wall time, every ``period_s`` seconds.

    A tick that ends late does not move the schedule: the next ticks run without waiting
    until the loop has caught up, so a few milliseconds lost to another thread (the GIL,
    a browser rendering on the same cores) cost no simulated time. Only a lag beyond
    ``max_lag_s`` (a stall: a debugger, a suspended process) is dropped, and added to
    :attr:`lost_s`.

    Args:
        period_s: the tick period (s).
        max_lag_s: the largest lag caught up by ticking without waiting (s).
    """

    def __init__(self, period_s: float, max_lag_s: float = 0.1) -> None:
        if not period_s > 0 or not max_lag_s > 0:
            raise ValueError("period_s and max_lag_s must be > 0")
        self.period_s = period_s
        self.max_lag_s = max_lag_s
        self.lost_s = 0.0
        self.due = time.perf_counter()

    def restart(self) -> None:
        """The next tick is due one period from now."""
        self.due = time.perf_counter()

    def wait(self, sleep: Callable[[float], object] = time.sleep) -> None:
        """After a tick: wait (with ``sleep``) until the next one is due, or return at once
        while catching up."""
        self.due += self.period_s
        lag = time.perf_counter() - self.due
        if lag < 0:
            sleep(-lag)
        elif lag > self.max_lag_s:
            self.lost_s += lag
            self.due = time.perf_counter()
